#!/bin/sh
# run_case.sh -- one command line test case from cases.txt (see there).
#   run_case.sh EXE H5CHECK WORKDIR EXIT CHECKS ARGS POST
# Runs EXE ARGS in a fresh WORKDIR, then asserts: the exit status is EXIT;
# every CHECKS item holds; every POST command succeeds; and no temporary
# "*.tmp.*" file was left behind.  Items are separated by "&&".
exe=$1 h5check=$2 dir=$3 want=$4 checks=$5 args=$6 post=$7
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 1
set -f # ARGS is split on blanks on purpose, but never globbed
# shellcheck disable=SC2086
"$exe" $args >stdout.txt 2>stderr.txt
rc=$?
bad=0
say() { echo "FAIL: $*"; bad=1; }
[ "$rc" = "$want" ] || say "exit status $rc, expected $want"

rest=$checks
while [ -n "$rest" ]; do
  item=${rest%%&&*}
  case $rest in *'&&'*) rest=${rest#*&&} ;; *) rest= ;; esac
  item=$(echo "$item" | sed 's/^ *//; s/ *$//')
  case $item in
  '') ;;
  stdout!~*) grep -Eq -- "${item#stdout!~}" stdout.txt && say "stdout matches '${item#stdout!~}'" ;;
  stderr!~*) grep -Eq -- "${item#stderr!~}" stderr.txt && say "stderr matches '${item#stderr!~}'" ;;
  stdout~*) grep -Eq -- "${item#stdout~}" stdout.txt || say "stdout lacks '${item#stdout~}'" ;;
  stderr~*) grep -Eq -- "${item#stderr~}" stderr.txt || say "stderr lacks '${item#stderr~}'" ;;
  file=*) [ -s "${item#file=}" ] || say "file ${item#file=} missing" ;;
  nofile=*) [ -e "${item#nofile=}" ] && say "file ${item#nofile=} exists" ;;
  *) say "bad check '$item' in cases.txt" ;;
  esac
done

rest=$post
while [ -n "$rest" ]; do
  cmd=${rest%%&&*}
  case $rest in *'&&'*) rest=${rest#*&&} ;; *) rest= ;; esac
  cmd=$(echo "$cmd" | sed 's/^ *//; s/ *$//')
  [ -z "$cmd" ] && continue
  set -- $cmd
  if [ "$1" = h5check ]; then shift; "$h5check" "$@" || say "h5check $*"; fi
done

leftover=$(find . -name '*.tmp.*' -o -name '.memrt-*' | head -n 5)
[ -z "$leftover" ] || say "temporary files left: $leftover"

if [ $bad != 0 ]; then
  echo "---- command: $exe $args"
  echo "---- stdout:"; cat stdout.txt
  echo "---- stderr:"; cat stderr.txt
  exit 1
fi
exit 0
