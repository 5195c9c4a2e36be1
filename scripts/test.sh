#!/usr/bin/env bash
# The whole test suite: set up (packages, build), then run ctest twice --
# once on the normal build and once on a build with
# -fsanitize=address,undefined.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
jobs=$(nproc)

echo "== tests: normal build ==" >&2
ctest --test-dir build --output-on-failure -j"$jobs"

echo "== tests: -fsanitize=address,undefined build ==" >&2
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DMEMC_SANITIZE=ON >/dev/null
cmake --build build-asan -j"$jobs"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-asan --output-on-failure -j"$jobs" -LE nosan
