#!/usr/bin/env bash
# check.sh MEMC SPEC WORKDIR CASEFILE CASE -- run one geometry case.
#
# A case file holds blocks:   case NAME
#                             run  ARGS...          (arguments of ./SPEC; must exit 0)
#                             runexit CODE ARGS...  (must exit with CODE)
#                             stderr TEXT           (the last run's stderr contains TEXT)
#                             nostderr TEXT         (... and does not contain TEXT)
#                             expect ROW COLUMN VALUE TOL [abs|rel]
#                             max    FROM TO COLUMN LO HI   (max of COLUMN over rows whose
#                                                          first column is in [FROM,TO])
#                             argmax FROM TO COLUMN LO HI   (where that max is)
#                             compare ROWVAL COLUMN TOL    (against the previous run's CSV)
#                             same ROW COL1 COL2 TOL       (two columns of one row agree, relative)
# ROW is a row index (0 = first data row), "last", "v=X" (the row whose
# first column equals X) or "KIND#K" (the K-th row whose `event` column,
# the last, is KIND: fold#1 is the first located fold of a continuation).
#                             events KIND N         (exactly N rows have event KIND)  A run line replaces the current CSV; compare
# lines check the current run against the previous one, at the row whose
# first column equals ROWVAL.  Every check prints what it measured.
set -euo pipefail
memc=$1 spec=$2 work=$3 casefile=$4 want=$5
spec=$(realpath "$spec"); casefile=$(realpath "$casefile")
mkdir -p "$work"; cd "$work"
name=$(basename "$spec" .mem)
"$memc" "$spec" -o "./$name"
fail=0 in=0 prev="" cur="" n=0
pick() { # csv row column -> value
  awk -F, -v row="$2" -v col="$3" '
    NR==1 { for (i=1;i<=NF;i++) { h=$i; sub(/ \[.*$/,"",h); if (h==col) c=i } ; next }
    { v[NR-2]=$c; k[NR-2]=$1; ev[NR-2]=$NF; n=NR-1 }
    END { if (!c) { print "nocol"; exit }
          if (row=="last") { print v[n-1]; exit }
          if (row ~ /^v=/) { x=substr(row,3); for (i=0;i<n;i++) if (k[i]+0==x+0) { print v[i]; exit } ; print "norow"; exit }
          if (row ~ /#/) { split(row, q, "#"); m=0; for (i=0;i<n;i++) if (ev[i]==q[1] && ++m==q[2]+0) { print v[i]; exit } ; print "norow"; exit }
          if (row in v) print v[row]; else print "norow" }' "$1"
}
relclose() { # P Q TOL -> 1 when both are numbers and |P-Q| <= TOL |Q|
  awk -v p="$1" -v q="$2" -v t="$3" 'BEGIN { num="^[-+0-9.eE]+$"
    if (p !~ num || q !~ num) { print 0; exit }
    e=p-q; if (e<0) e=-e; s=(q<0?-q:q); print (e <= t*s) ? 1 : 0 }'
}
while read -r kw a b c d e f; do
  case "$kw" in ""|\#*) continue;; esac
  if [ "$kw" = case ]; then in=0; [ "$a" = "$want" ] && in=1; continue; fi
  [ $in = 1 ] || continue
  case "$kw" in
  run|runexit)
    want_rc=0
    if [ "$kw" = runexit ]; then want_rc=$a; a=""; fi
    n=$((n+1)); prev=$cur; cur="run$n.csv"
    args="$a $b $c $d $e $f"
    set +e
    # shellcheck disable=SC2086
    "./$name" --quiet --no-h5 --csv "$cur" $args 2> "run$n.err"
    rc=$?
    set -e
    echo "run ./$name $args -> exit $rc (expected $want_rc), $(($(wc -l < "$cur") - 1)) steps"
    if [ $rc != "$want_rc" ]; then cat "run$n.err"; fail=1; fi ;;
  stderr)
    pat="$a $b $c $d $e $f"; pat="${pat%"${pat##*[! ]}"}"
    if grep -qF -- "$pat" "run$n.err"; then echo "  ok     stderr says '$pat'"
    else echo "  FAIL   stderr lacks '$pat':"; cat "run$n.err"; fail=1; fi ;;
  events)
    got=$(awk -F, -v kind="$a" 'NR > 1 && $NF == kind { m++ } END { print m+0 }' "$cur")
    if [ "$got" = "$b" ]; then echo "  ok     $got rows with event '$a'"
    else echo "  FAIL   $got rows with event '$a', expected $b"; fail=1; fi ;;
  nostderr)
    pat="$a $b $c $d $e $f"; pat="${pat%"${pat##*[! ]}"}"
    if grep -qF -- "$pat" "run$n.err"; then echo "  FAIL   stderr says '$pat':"; cat "run$n.err"; fail=1
    else echo "  ok     stderr does not say '$pat'"; fi ;;
  expect)
    got=$(pick "$cur" "$a" "$b")
    ok=$(awk -v g="$got" -v x="$c" -v t="$d" -v m="${e:-rel}" 'BEGIN {
      if (g !~ /^[-+0-9.eE]+$/ && g !~ /^-?(inf|nan)/) { print 0; exit }
      err = g - x; if (err < 0) err = -err
      if (m == "abs") print (err <= t) ? 1 : 0; else print (err <= t * (x < 0 ? -x : x)) ? 1 : 0 }')
    printf '  %-6s %-14s %-5s = %-16s expected %s (%s tol %s)\n' "$([ "$ok" = 1 ] && echo ok || echo FAIL)" "$b" "$a" "$got" "$c" "${e:-rel}" "$d"
    [ "$ok" = 1 ] || fail=1 ;;
  max|argmax)
    got=$(awk -F, -v lo="$a" -v hi="$b" -v col="$c" -v kind="$kw" '
      NR==1 { for (i=1;i<=NF;i++) { h=$i; sub(/ \[.*$/,"",h); if (h==col) k=i } ; next }
      ($1+0 >= lo+0 && $1+0 <= hi+0) { if (!s || $k+0 > m) { m=$k+0; at=$1; s=1 } }
      END { if (!s) print "norow"; else print (kind=="max") ? m : at }' "$cur")
    ok=$(awk -v g="$got" -v lo="$d" -v hi="$e" 'BEGIN { print (g ~ /^[-+0-9.eE]+$/ && g+0 >= lo+0 && g+0 <= hi+0) ? 1 : 0 }')
    printf '  %-6s %s of %s over [%s, %s] = %s, expected in [%s, %s]\n' "$([ "$ok" = 1 ] && echo ok || echo FAIL)" "$kw" "$c" "$a" "$b" "$got" "$d" "$e"
    [ "$ok" = 1 ] || fail=1 ;;
  same)
    g1=$(pick "$cur" "$a" "$b"); g2=$(pick "$cur" "$a" "$c")
    ok=$(relclose "$g1" "$g2" "$d")
    printf '  %-6s %s = %s and %s = %s at row %s agree to %s relative\n' "$([ "$ok" = 1 ] && echo ok || echo FAIL)" "$b" "$g1" "$c" "$g2" "$a" "$d"
    [ "$ok" = 1 ] || fail=1 ;;
  compare)
    g1=$(pick "$prev" "v=$a" "$b"); g2=$(pick "$cur" "v=$a" "$b")
    ok=$(relclose "$g1" "$g2" "$c")
    printf '  %-6s %s at %s: %s (tighter: %s), relative change allowed %s\n' "$([ "$ok" = 1 ] && echo ok || echo FAIL)" "$b" "$a" "$g1" "$g2" "$c"
    [ "$ok" = 1 ] || fail=1 ;;
  *) echo "check.sh: unknown keyword '$kw' in $casefile" >&2; exit 2 ;;
  esac
done < "$casefile"
[ $n -gt 0 ] || { echo "check.sh: no case '$want' in $casefile" >&2; exit 2; }
exit $fail
