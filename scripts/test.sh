#!/usr/bin/env bash
# The whole test suite (what CI runs): set up (packages, build, install),
# then
#   1. a Release build with the user's default flags (no -Werror), which
#      must configure and build on any compiler (issue 8);
#   2. ctest on the normal build (setup.sh built it with -DMEMC_WERROR=ON);
#   3. ctest on a build with -fsanitize=address,undefined (-Werror too);
#   4. a bounded libFuzzer run over the compiler (tests/fuzz/README.md),
#      when clang is available.
set -euo pipefail
cd "$(dirname "$0")/.."
MEMC_WERROR=ON bash scripts/setup.sh   # builds ./build with -Werror
jobs=$(nproc)

echo "== Release build (user defaults: warnings are not errors) ==" >&2
cmake -S . -B build-release -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build-release -j"$jobs" >/dev/null

echo "== tests: normal build (-Werror) ==" >&2
ctest --test-dir build --output-on-failure -j"$jobs"

echo "== tests: -fsanitize=address,undefined build ==" >&2
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DMEMC_SANITIZE=ON -DMEMC_WERROR=ON >/dev/null
cmake --build build-asan -j"$jobs"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE nosan

if [ -x tests/fuzz/run.sh ] || [ -f tests/fuzz/run.sh ]; then
  echo "== fuzzing (bounded) ==" >&2
  bash tests/fuzz/run.sh "${MEMC_FUZZ_SECONDS:-60}"
fi
