#!/bin/sh
# run_diag.sh MEMC SPEC -- check memc's diagnostics for SPEC against the
# `# expect: LINE:COL: error|warning: MESSAGE` lines in SPEC (and optional
# `# expect-hint: TEXT` lines).  Every expected diagnostic must appear
# exactly, no other error or warning may appear, and memc must fail iff
# an error is expected.  memc runs with --dump=model, which stops after the
# semantic check.
memc=$1
spec=$2
out=$(mktemp) || exit 2
trap 'rm -f "$out"' EXIT
"$memc" --dump=model "$spec" >/dev/null 2>"$out"
rc=$?
fail=0
n_err=0
n_warn=0
exp=$(sed -n 's/^# expect: //p' "$spec")
if [ -n "$exp" ]; then
  while IFS= read -r line; do
    case $line in
      *": error: "*) n_err=$((n_err + 1)) ;;
      *": warning: "*) n_warn=$((n_warn + 1)) ;;
    esac
    if ! grep -Fxq -- "$spec:$line" "$out"; then
      echo "missing diagnostic: $spec:$line"
      fail=1
    fi
  done <<EOF2
$exp
EOF2
fi
hints=$(sed -n 's/^# expect-hint: //p' "$spec")
if [ -n "$hints" ]; then
  while IFS= read -r h; do
    if ! grep -Fxq -- "  hint: $h" "$out"; then
      echo "missing hint: $h"
      fail=1
    fi
  done <<EOF2
$hints
EOF2
fi
got_err=$(grep -c "^$spec:[0-9]*:[0-9]*: error: \|^$spec: error: " "$out")
got_warn=$(grep -c "^$spec:[0-9]*:[0-9]*: warning: " "$out")
if [ "$got_err" -ne "$n_err" ] || [ "$got_warn" -ne "$n_warn" ]; then
  echo "expected $n_err error(s) and $n_warn warning(s), got $got_err and $got_warn"
  fail=1
fi
if [ "$n_err" -gt 0 ] && [ "$rc" -eq 0 ]; then
  echo "memc succeeded although errors were expected"
  fail=1
fi
if [ "$n_err" -eq 0 ] && [ "$rc" -ne 0 ]; then
  echo "memc failed (status $rc) although no error was expected"
  fail=1
fi
# every error carries a source line, a caret and a hint
if [ "$n_err" -gt 0 ] && ! grep -q '^      | *^$' "$out"; then
  echo "no caret line in the diagnostics"
  fail=1
fi
if [ "$got_err" -gt 0 ] && [ "$(grep -c '^  hint: ' "$out")" -lt 1 ]; then
  echo "no hint line in the diagnostics"
  fail=1
fi
if [ $fail -ne 0 ]; then
  echo "---- memc said:"
  cat "$out"
fi
exit $fail
