#!/bin/sh
# run_dump.sh MEMC SPEC EXPECTED -- `memc --dump=model SPEC` must print
# exactly EXPECTED (a golden file, reviewed by hand when it was made: the
# lowering of lets, derivatives, phase ends and aggregates).  The format is
# that of sema_dump_model and dag_print; regenerate deliberately with
#   memc --dump=model SPEC > EXPECTED   and review the diff.
out=$(mktemp) || exit 2
trap 'rm -f "$out"' EXIT
"$1" --dump=model "$2" >"$out" || { echo "memc failed on $2"; exit 1; }
diff -u "$3" "$out"
