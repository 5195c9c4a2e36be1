#!/usr/bin/env bash
# Benchmark: the tether sweep of seed Fig. S1 (specs/pull.mem, 150 steps to
# 150 nm) with memc against scipy's solve_bvp (the peer), both measured in
# this run on this machine, at the same tolerance.  Prints the ratio.
# Usage: bash bench/tether.sh [RTOL]   (needs memc on PATH: scripts/setup.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
tol=${1:-1e-3}  # note: scipy needs > 200000 nodes for rtol <= 2e-4 (bench/README.md)
if ! /usr/bin/python3 -c "import scipy" 2>/dev/null; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-scipy >/dev/null
fi
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
memc specs/pull.mem -o "$work/pull"
best=1e9
for i in 1 2 3; do
  s=$(date +%s.%N)
  "$work/pull" --quiet --tol "$tol" --no-h5 --csv "$work/pull.csv"
  e=$(date +%s.%N)
  best=$(awk -v s="$s" -v e="$e" -v b="$best" 'BEGIN { t = e - s; print (t < b) ? t : b }')
done
F=$(tail -1 "$work/pull.csv" | cut -d, -f3)
peer=$(/usr/bin/python3 bench/peer_tether_scipy.py "$tol")
pt=$(echo "$peer" | awk '/scipy_seconds/{print $2}')
pF=$(echo "$peer" | awk '/scipy_F150/{print $2}')
printf 'tether sweep, 151 steps, rtol %s\n' "$tol"
printf '  memc  : %8.4f s   F(150 nm) = %s pN\n' "$best" "$F"
printf '  scipy : %8.4f s   F(150 nm) = %s pN\n' "$pt" "$pF"
printf '  speedup memc / scipy solve_bvp: %.1fx\n' "$(awk -v a="$pt" -v b="$best" 'BEGIN { print a / b }')"
printf '  (analytic 2 pi sqrt(sigma kappa) = 8.885766 pN)\n'
