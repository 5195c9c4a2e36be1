#!/usr/bin/env bash
# Benchmark: the shell runtime's speed on the issue's case, a 40 x 40
# degree-2 tube (tests/shell/cylinder.mem with L = 100 nm: 5,040 unknowns),
# against the issue's goal of <= 1.8 s a load step.  No peer: the figure
# is absolute (wall time on this machine, printed with the load average).
# Step 0 relaxes the 9 nm reference cylinder to the rest radius; step 1
# is the load step, sigma 0.1 -> 0.11 pN/nm from step 0's state, with the
# program's default reference updates (40 at most; unconverged by then,
# the step fails).  Prints, per step, the outer loop's solves, Newton
# iterations and factorizations (the program's verbose stderr, kept in
# the scratch log), the Newton iterations (all solves of the reference updates), the wall
# time, and the time per Newton iteration (from the HDF5 file's
# /steps/NNNNNN@seconds and @newton_its).
# Usage: bash bench/shell.sh [NU NV]   (MEMC: the memc to use, default memc)
set -euo pipefail
cd "$(dirname "$0")/.."
nu=${1:-40} nv=${2:-40}
memc=${MEMC:-memc}
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
"$memc" tests/shell/cylinder.mem -o "$work/tube"
export OMPI_MCA_plm=isolated OMPI_MCA_btl=self,vader OMPI_ALLOW_RUN_AS_ROOT=1 \
  OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
"$work/tube" --degree 2 --mesh "${nu}x${nv}" --set L=100 \
  --sweep sigma=0.1:0.11:1 --h5 "$work/tube.h5" --csv "$work/tube.csv" 2> "$work/log"
grep "memshell: converged" "$work/log" | sed "s/^memshell: /  outer loop: /"
/usr/bin/python3 - "$work/tube.h5" "$nu" "$nv" <<'PY'
import math, os, sys
import h5py
f = h5py.File(sys.argv[1], "r")
print("shell tube %sx%s, degree %d, load average %.1f" %
      (sys.argv[2], sys.argv[3], f.attrs["degree"], os.getloadavg()[0]))
for k in sorted(f["steps"]):
    s = f["steps"][k]
    n, t = int(s.attrs["newton_its"]), float(s.attrs["seconds"])
    print("  step %s (sigma %.3f): %3d Newton iterations, %7.2f s, %.3f s an iteration"
          % (k, s.attrs["value"], n, t, t / n))
r = f["summary/radius_mean_nm"][:]
print("  rest radius %.6f nm (closed form %.6f)" % (r[-1], math.sqrt(20 / (4 * 0.11))))
PY
