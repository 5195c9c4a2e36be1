#!/bin/sh
# run_dump.sh MEMC SPEC EXPECTED -- `memc --dump=model SPEC` must print
# exactly EXPECTED (a golden file, reviewed by hand when it was made: the
# lowering of lets, derivatives, phase ends and aggregates); if a sibling
# file with the extension .ast exists, `memc --dump=ast SPEC` must print it.
# The formats are those of dump_model / dump_ast (dump.c) and dag_print;
# regenerate deliberately with
#   memc --dump=model SPEC > EXPECTED   and review the diff.
out=$(mktemp) || exit 2
trap 'rm -f "$out"' EXIT
"$1" --dump=model "$2" >"$out" || { echo "memc failed on $2"; exit 1; }
diff -u "$3" "$out" || exit 1
ast="${3%.model}.ast"
if [ -f "$ast" ]; then
  "$1" --dump=ast "$2" >"$out" || { echo "memc --dump=ast failed on $2"; exit 1; }
  diff -u "$ast" "$out" || exit 1
fi
exit 0
