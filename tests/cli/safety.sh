#!/bin/sh
# safety.sh LIN H5CHECK WORKDIR -- output safety and interruption (issue 8,
# items 2, 3, 4, 5c, 7a, 7b): results go only to regular files, through an
# exclusive temporary in the target's directory with the target's mode;
# output paths are checked before the solve; the HDF5 file holds every
# converged step after SIGINT, SIGTERM and kill -9; stdout write errors
# fail the run.  Never touches a real device: FIFOs and symlinks in WORKDIR.
lin=$1 h5check=$2 dir=$3
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 1
bad=0
say() { echo "FAIL: $*"; bad=1; }
temps() { find . -name '.memrt-*' -o -name '*.tmp.*' | head -n 3; }
long="-q --sweep p=0.5:2:1000000" # far more steps than the test waits for

# -- 2: a symlink at the target is refused, its target untouched
echo victim >victim.txt
ln -s victim.txt link.h5
"$lin" -q --no-sweep --h5 link.h5 2>err.txt; rc=$?
[ $rc = 2 ] || say "symlink target: exit $rc, want 2"
grep -q "symbolic link" err.txt || say "symlink target: $(cat err.txt)"
[ -L link.h5 ] && [ "$(cat victim.txt)" = victim ] || say "symlink replaced"
ln -s victim.txt link.csv
"$lin" -q --no-sweep --no-h5 --csv link.csv 2>err.txt; rc=$?
[ $rc = 2 ] && [ -L link.csv ] && [ "$(cat victim.txt)" = victim ] ||
  say "CSV symlink: exit $rc, $(cat err.txt)"
# a FIFO (standing in for a device node) is refused, not replaced
mkfifo fifo.h5
"$lin" -q --no-sweep --h5 fifo.h5 2>err.txt; rc=$?
[ $rc = 2 ] && [ -p fifo.h5 ] || say "FIFO: exit $rc, replaced? $(ls -l fifo.h5)"
grep -q "not a regular file" err.txt || say "FIFO: $(cat err.txt)"
# a hard-linked file is refused (replacing it would break the link)
echo old >hard.csv && ln hard.csv hard2.csv
"$lin" -q --no-sweep --no-h5 --csv hard.csv 2>err.txt; rc=$?
[ $rc = 2 ] && grep -q "hard links" err.txt && [ "$(cat hard2.csv)" = old ] ||
  say "hard link: exit $rc, $(cat err.txt)"
# the old predictable temporary name cannot redirect the write
echo victim >victim2.txt
sh -c 'ln -s victim2.txt out.csv.tmp.$$; exec "$0" -q --no-sweep --no-h5 --csv out.csv' "$lin" ||
  say "csv with a planted temp symlink failed"
[ "$(cat victim2.txt)" = victim ] || say "planted temp symlink followed"
rm -f out.csv.tmp.*
# the mode of an existing file is kept
echo old >m.csv && chmod 600 m.csv && echo old >m.h5 && chmod 640 m.h5
"$lin" -q --no-sweep --csv m.csv --h5 m.h5 || say "mode run failed"
[ "$(stat -c %a m.csv)" = 600 ] || say "CSV mode $(stat -c %a m.csv), want 600"
[ "$(stat -c %a m.h5)" = 640 ] || say "HDF5 mode $(stat -c %a m.h5), want 640"
grep -q '^step,' m.csv || say "m.csv not written"
# a name near NAME_MAX works (the temporary has a short name of its own)
n250=$(printf 'x%.0s' $(seq 1 250))
"$lin" -q --no-sweep --h5 "$n250.h5" --csv "$n250.c" || say "long name failed"
[ -s "$n250.h5" ] && [ -s "$n250.c" ] || say "long names not written"

# -- 7a: output paths are checked before anything is solved
"$lin" $long --h5 no/dir/x.h5 2>err.txt; rc=$?
[ $rc = 2 ] && grep -q "does not exist" err.txt || say "bad h5 dir: exit $rc"
"$lin" $long --no-h5 --csv no/dir/x.csv 2>err.txt; rc=$?
[ $rc = 2 ] && grep -q "does not exist" err.txt || say "bad csv dir: exit $rc"

# -- 5c: the same file under two names
"$lin" -q --no-sweep --csv ./same.out --h5 same.out 2>err.txt; rc=$?
[ $rc = 2 ] && grep -q "same file" err.txt || say "./same.out vs same.out: exit $rc"
"$lin" -q --no-sweep --csv "$PWD/lin.h5" 2>err.txt; rc=$?
[ $rc = 2 ] && grep -q "same file" err.txt || say "\$PWD/lin.h5: exit $rc"
ln -s . sub
"$lin" -q --no-sweep --csv sub/lin.h5 2>err.txt; rc=$?
[ $rc = 2 ] && grep -q "same file" err.txt || say "sub/lin.h5: exit $rc"

# -- 4: SIGTERM / SIGINT / kill -9 in the middle of a sweep
for s in TERM INT KILL; do
  rm -f lin.h5
  "$lin" $long --csv k.csv 2>err.txt &
  pid=$!
  i=0 # until a few steps are in the file (it is always consistent)
  # (without HDF5's lock, so the read never holds the writer off a file
  # (see the locking reader below); a read may catch the file just
  # swapped out and retry; a full check of a running file takes longer
  # than the next batch, so only @converged is read here, the whole file
  # after the signal)
  while [ $i -lt 300 ] &&
    ! HDF5_USE_FILE_LOCKING=FALSE "$h5check" steps lin.h5 3 >/dev/null 2>&1; do
    sleep 0.1
    i=$((i + 1))
  done
  kill -$s $pid
  wait $pid; rc=$?
  case $s in
  TERM) want=143 status=interrupted ;;
  INT) want=130 status=interrupted ;;
  KILL) want=137 status=running ;;
  esac
  [ $rc = $want ] || say "SIG$s: exit $rc, want $want ($(cat err.txt))"
  "$h5check" part lin.h5 $status 2 || say "SIG$s: file not readable/right"
  if [ $s != KILL ]; then
    grep -q "interrupted by SIG$s" err.txt || say "SIG$s: $(cat err.txt)"
    [ "$(wc -l <k.csv)" -ge 3 ] || say "SIG$s: CSV lacks the converged steps"
  fi
  [ -z "$(temps)" ] || [ $s = KILL ] || say "SIG$s: temporaries left: $(temps)"
done
rm -f .memrt-* 2>/dev/null
# a reader holding the running file open with HDF5's own file locking (as
# h5py does): it can open the file (the writer never has the file at the
# path open), and the writer goes on past it (the file it would reopen is
# held, so it writes a fresh copy of the file at the path instead)
rm -f lin.h5
"$lin" $long 2>err.txt &
pid=$!
i=0
while [ $i -lt 300 ] &&
  ! HDF5_USE_FILE_LOCKING=FALSE "$h5check" steps lin.h5 3 >/dev/null 2>&1; do
  sleep 0.1
  i=$((i + 1))
done
"$h5check" hold lin.h5 1.2 || say "a locking reader cannot open the running file"
HDF5_USE_FILE_LOCKING=FALSE "$h5check" steps lin.h5 3 >/dev/null 2>&1 ||
  say "no steps in the file while a reader held it"
kill -TERM $pid
wait $pid; rc=$?
[ $rc = 143 ] || say "writer with a locking reader: exit $rc, want 143 ($(cat err.txt))"
"$h5check" part lin.h5 interrupted 2 || say "with a locking reader: file not readable/right"
[ -z "$(temps)" ] || say "with a locking reader: temporaries left: $(temps)"
rm -f .memrt-* 2>/dev/null
# kill -9 at random moments: the file at the path is always consistent
# (it is never written while it has the name; a single-file writer failed
# about 1 in 30 of these)
for i in 1 2 3 4 5 6 7 8 9 10 11 12; do
  rm -f lin.h5
  "$lin" $long 2>/dev/null &
  pid=$!
  j=0
  while [ ! -s lin.h5 ] && [ $j -lt 100 ]; do sleep 0.1; j=$((j + 1)); done
  sleep 0.$((i % 7))
  kill -9 $pid
  wait $pid
  "$h5check" part lin.h5 running 0 >/dev/null ||
    say "kill -9 at 0.$((i % 7)) s: inconsistent file"
done
rm -f .memrt-* 2>/dev/null

# kill -9 and SIGTERM before the first batch (0.25 s after the start):
# kill -9 leaves the older file at the path untouched and no temporary;
# SIGTERM writes every converged step in one pass (`interrupted`).  On a
# loaded machine the signal may come after the first batch (then the
# streamed file's rules apply) or, for SIGTERM, before the handlers (then
# no file is written: the old one stays); each case is checked as such.
for i in 1 2 3; do
  echo old >lin.h5
  "$lin" $long 2>/dev/null &
  pid=$!
  sleep 0.0$((3 * i))
  kill -9 $pid
  wait $pid
  if [ "$(cat lin.h5 2>/dev/null)" = old ]; then
    [ -z "$(temps)" ] || say "kill -9 before the first batch: temporaries: $(temps)"
  else
    "$h5check" part lin.h5 running 0 >/dev/null ||
      say "kill -9 at 0.0$((3 * i)) s: neither the old file nor a consistent one"
  fi
  rm -f .memrt-* 2>/dev/null
  echo old >lin.h5
  "$lin" $long --csv k.csv 2>err.txt &
  pid=$!
  sleep 0.0$((3 * i))
  kill -TERM $pid
  wait $pid; rc=$?
  [ $rc = 143 ] || say "early SIGTERM: exit $rc, want 143 ($(cat err.txt))"
  if grep -q "interrupted by SIGTERM" err.txt; then
    "$h5check" part lin.h5 interrupted 0 >/dev/null ||
      say "early SIGTERM: file not readable/right ($(cat err.txt))"
    n=$(sed -n 's/.*after \([0-9]*\) converged.*/\1/p' err.txt)
    [ "$(wc -l <k.csv)" = $((n + 1)) ] || say "early SIGTERM: CSV rows"
    "$h5check" steps lin.h5 "$n" >/dev/null || say "early SIGTERM: steps lost"
  else
    [ "$(cat lin.h5)" = old ] || say "SIGTERM before the handlers: file replaced"
  fi
  [ -z "$(temps)" ] || say "early SIGTERM: temporaries left: $(temps)"
done
rm -f .memrt-* 2>/dev/null

# -- 3: a file size limit (a full disk) is a clean write error: no crash,
# no temporary left, exit 1
(ulimit -f 64; exec "$lin" -q --sweep p=0.5:2:400 2>err.txt); rc=$?
[ $rc = 1 ] || say "file size limit: exit $rc, want 1 ($(cat err.txt))"
grep -q "HDF5" err.txt || say "file size limit: no message: $(cat err.txt)"
[ -z "$(temps)" ] || say "file size limit: temporaries left: $(temps)"

# -- 7b: stdout write errors are errors
if [ -w /dev/full ]; then
  "$lin" --help >/dev/full 2>err.txt; rc=$?
  [ $rc = 1 ] && grep -q "standard output" err.txt || say "--help >/dev/full: exit $rc"
  "$lin" --no-sweep --no-h5 >/dev/full 2>err.txt; rc=$?
  [ $rc = 1 ] && grep -q "standard output" err.txt || say "table >/dev/full: exit $rc"
fi
[ $bad = 0 ] && echo "safety: ok"
exit $bad
