#!/bin/sh
# memc_safety.sh MEMC SPEC WORKDIR -- memc never overwrites its input and
# reports output problems as such (issue 8, items 6 and 7): a spec without
# the .mem extension or named ".mem", -o or --emit-c naming the spec, -o
# naming a directory or an unwritable place, and stdout write errors.
memc=$1 spec=$2 dir=$3
rm -rf "$dir" && mkdir -p "$dir/tmp" && cd "$dir" || exit 1
export TMPDIR="$dir/tmp"
bad=0
say() { echo "FAIL: $*"; bad=1; }
keep() { cmp -s "$spec" "$1" || say "$2: the spec was overwritten"; }
expect() { # expect RC REGEX WHAT -- after "$memc" ran into out.txt
  [ "$rc" = "$1" ] || say "$3: exit $rc, want $1: $(cat out.txt)"
  grep -Eq -- "$2" out.txt || say "$3: message lacks '$2': $(cat out.txt)"
  grep -q "a bug in memc" out.txt && say "$3: called a bug in memc"
}
cp "$spec" lin
"$memc" lin >out.txt 2>&1; rc=$?
expect 1 "would overwrite the spec lin" "memc lin"; keep lin "memc lin"
cp "$spec" .mem
"$memc" .mem >out.txt 2>&1; rc=$?
expect 1 "would overwrite the spec" "memc .mem"; keep .mem "memc .mem"
cp "$spec" s.mem
"$memc" s.mem -o s.mem >out.txt 2>&1; rc=$?
expect 1 "would overwrite the spec" "-o spec"; keep s.mem "-o spec"
"$memc" s.mem -o ./s.mem >out.txt 2>&1; rc=$?
expect 1 "would overwrite the spec" "-o ./spec"; keep s.mem "-o ./spec"
"$memc" s.mem --emit-c s.mem >out.txt 2>&1; rc=$?
expect 1 "would overwrite the spec" "--emit-c spec"; keep s.mem "--emit-c spec"
"$memc" s.mem --emit-c "$PWD/s.mem" -o x >out.txt 2>&1; rc=$?
expect 1 "would overwrite the spec" "--emit-c \$PWD/spec"; keep s.mem "--emit-c abs"
[ -e x ] && say "--emit-c spec: built x anyway"
mkdir d
"$memc" s.mem -o d >out.txt 2>&1; rc=$?
expect 1 "it is a directory" "-o DIR"
"$memc" s.mem -o no/such/dir/x >out.txt 2>&1; rc=$?
expect 1 "cannot write no/such/dir/x" "-o missing dir"
[ -z "$(ls tmp)" ] || say "temporary directories left in TMPDIR: $(ls tmp)"
ls -a | grep -q '^[.]memc-' && say "temporary executables left"
# a good build still works, with an ordinary executable mode
"$memc" s.mem -o good >out.txt 2>&1 || say "good build failed: $(cat out.txt)"
[ -x good ] && ./good -q --no-h5 || say "good: does not run"
m=$(stat -c %a good)
case $m in 7[0-7][0-7]) ;; *) say "executable mode $m" ;; esac
# stdout errors are errors
if [ -w /dev/full ]; then
  "$memc" --help >/dev/full 2>out.txt; rc=$?
  expect 1 "standard output" "--help >/dev/full"
  "$memc" s.mem --dump=c >/dev/full 2>out.txt; rc=$?
  expect 1 "standard output" "--dump=c >/dev/full"
  "$memc" s.mem --emit-c - >/dev/full 2>out.txt; rc=$?
  [ $rc != 0 ] || say "--emit-c - >/dev/full: exit 0"
fi
[ $bad = 0 ] && echo "memc_safety: ok"
exit $bad
