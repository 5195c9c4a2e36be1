#!/usr/bin/env bash
# bench/run.sh -- the benchmark harness (issue 10): memc's default runs
# against AUTO-07p and scipy's solve_bvp, measured in this run on this
# machine, in interleaved pairs.  Not part of the test suite.
#
#   bash bench/run.sh [--runs N] [--peer-runs N] [--cases tether_auto,tether_scipy,tube_scipy]
#
# Installs what it needs when run as root (Debian: auto-07p, gfortran,
# python3-scipy; idempotent), builds memc and libmemrt in build-bench/
# (RelWithDebInfo) and runs bench/bench.py.  BENCH_BUILD and BENCH_WORK
# override the build and scratch directories.
set -euo pipefail
cd "$(dirname "$0")/.."
need=()
command -v gfortran >/dev/null || need+=(gfortran)
[ -d /usr/lib/auto-07p/lib ] || need+=(auto-07p)
/usr/bin/python3 -c "import scipy, numpy" 2>/dev/null || need+=(python3-scipy python3-numpy)
command -v cmake >/dev/null || need+=(cmake)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" != 0 ]; then
    echo "bench/run.sh: missing ${need[*]}; run as root to install them" >&2
    exit 2
  fi
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need[@]}" >/dev/null
fi
build=${BENCH_BUILD:-build-bench}
case $build in /*) ;; *) build=$PWD/$build ;; esac
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j2 --target memc >/dev/null
work=${BENCH_WORK:-$(mktemp -d)}
if [ -z "${BENCH_WORK:-}" ]; then trap 'rm -rf "$work"' EXIT; fi
# memc compiles and links against the runtime of this build
export PATH="$build/compiler:$PATH"
/usr/bin/python3 bench/bench.py "$work" "$build/compiler/memc" "$@"
