#!/bin/sh
# sema_checks.sh MEMC SPEC WORKDIR -- constant checks and name lookup
# (issue 8, item 7): a default of log(0), sqrt(-1), 1e308*10 or 1/0 is an
# error; a spec sweep "from 1 to 1" is refused like the CLI's; sweep step
# limits are the CLI's (10^6); 60,000 lets check in well under a second
# (a linear name scan took 18 s).
memc=$1 spec=$2 dir=$3
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 1
bad=0
say() { echo "FAIL: $*"; bad=1; }
with() { # with FILE LINE...: the spec plus lines after "state y"
  f=$1
  shift
  awk -v add="$(printf '%s\n' "$@")" '{print} /^state y$/ {print add}' \
    "$spec" >"$f"
}
for d in 'log(0)' 'sqrt(-1)' '1e308*10' '1/0' '-log(0)'; do
  with d.mem "param k = $d"
  "$memc" d.mem --dump=model >/dev/null 2>err.txt && say "default $d accepted"
  grep -q "the default of param 'k' is not a finite number" err.txt ||
    say "default $d: $(cat err.txt)"
done
with ok.mem "param k = 1e308*1.5"
"$memc" ok.mem --dump=model >/dev/null 2>err.txt || say "1.5e308 refused"
with sw.mem "param k = 1"
echo "sweep k from 1 to 1 steps 4" >>sw.mem
"$memc" sw.mem --dump=model >/dev/null 2>err.txt && say "sweep from 1 to 1 accepted"
grep -q "goes from 1 to 1" err.txt || say "sweep 1..1: $(cat err.txt)"
with sw2.mem "param k = 1"
echo "sweep k from 1 to 2 steps 2000000" >>sw2.mem
"$memc" sw2.mem --dump=model >/dev/null 2>err.txt && say "2e6 sweep steps accepted"
grep -q "from 1 to 1000000" err.txt || say "sweep steps: $(cat err.txt)"
awk 'BEGIN { for (i = 0; i < 60000; i++) printf "let a%d = %d\n", i, i }' >lets.txt
awk '{print} /^state y$/ { while ((getline l < "lets.txt") > 0) print l }' \
  "$spec" >lets.mem
start=$(date +%s)
"$memc" lets.mem --dump=model >/dev/null 2>err.txt || say "60000 lets failed: $(head -3 err.txt)"
el=$(($(date +%s) - start))
[ $el -le 3 ] || say "60000 lets took $el s"
[ $bad = 0 ] && echo "sema_checks: ok"
exit $bad
