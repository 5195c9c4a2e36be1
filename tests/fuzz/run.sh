#!/usr/bin/env bash
# run.sh [SECONDS] -- coverage-guided fuzzing of memc and of the runtime's
# command line with clang's libFuzzer (README.md).  Builds build-fuzz/
# (CC=clang, -DMEMC_FUZZ=ON: ASan+UBSan+coverage), runs each harness for
# SECONDS (default 60) on its in-tree corpus with its dictionary, and
# merges every input that adds coverage back into tests/fuzz/corpus/ (commit
# the new files).  Crashes are kept in build-fuzz/findings/ and fail the
# run.  Needs clang (Debian: clang, libclang-rt-dev).
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD # absolute paths: fuzz_cli works in a scratch directory
secs=${1:-60}
jobs=$(nproc)
command -v clang >/dev/null || { echo "run.sh: clang not found" >&2; exit 1; }
CC=clang cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DMEMC_FUZZ=ON >/dev/null
cmake --build build-fuzz -j"$jobs" --target fuzz_compiler fuzz_cli >/dev/null
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
mkdir -p build-fuzz/findings
status=0
for h in compiler cli; do
  corpus=$root/tests/fuzz/corpus/$h
  work=$root/build-fuzz/work-$h
  rm -rf "$work" && mkdir -p "$work"
  echo "== fuzz_$h for ${secs}s (corpus: $(ls "$corpus" | wc -l) files) ==" >&2
  # new inputs go to $work; the in-tree corpus is only read
  if ! "$root"/build-fuzz/tests/fuzz/fuzz_$h "$work" "$corpus" \
      -dict="$root"/tests/fuzz/$([ $h = compiler ] && echo memc || echo cli).dict \
      -fork=1 -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
      -max_len=8192 -close_fd_mask=3 -print_final_stats=1 \
      -artifact_prefix="$root"/build-fuzz/findings/$h- 2>build-fuzz/fuzz-$h.log; then
    echo "run.sh: fuzz_$h found a problem (build-fuzz/findings/, log build-fuzz/fuzz-$h.log):" >&2
    tail -n 40 build-fuzz/fuzz-$h.log >&2
    status=1
  fi
  grep -E "^#[0-9]+.*DONE" build-fuzz/fuzz-$h.log >&2 || true
  # keep what adds coverage, in the tree
  before=$(ls "$corpus" | wc -l)
  "$root"/build-fuzz/tests/fuzz/fuzz_$h -merge=1 "$corpus" "$work" -close_fd_mask=3 \
    2>>build-fuzz/fuzz-$h.log || status=1
  echo "corpus $corpus: $before -> $(ls "$corpus" | wc -l) files" >&2
done
exit $status
