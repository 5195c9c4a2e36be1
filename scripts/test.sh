#!/usr/bin/env bash
# The whole test suite (what CI runs): set up (packages, build, install),
# then
#   1. a Release build with the user's default flags (no -Werror), which
#      must configure and build on any compiler (issue 8);
#   2. ctest on the normal build (setup.sh built it with -DMEMC_WERROR=ON);
#   3. ctest on a build with -fsanitize=address,undefined (-Werror too);
#   4. random generated specs through memc and the programs (sanitizers);
#   5. a bounded libFuzzer run (>= 60 s per harness) over the compiler and
#      the runtime's command line (tests/fuzz/README.md); new coverage is
#      merged into tests/fuzz/corpus/ (commit it).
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
echo "== generated specs through memc and the programs (sanitizers) ==" >&2
python3 tests/fuzz/specgen.py --memc "$PWD/build-asan/compiler/memc" -n 10 -s "${MEMC_SPECGEN_SEED:-1}"

echo "== coverage-guided fuzzing, ${MEMC_FUZZ_SECONDS:-60}s per harness ==" >&2
bash tests/fuzz/run.sh "${MEMC_FUZZ_SECONDS:-60}"
