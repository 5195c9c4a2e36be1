#!/usr/bin/env bash
# run_pull_cont.sh MEMC SRCDIR WORKDIR -- the tether pull's force maximum
# (seed Fig. S1) passed by pseudo-arclength continuation in the height h:
# specs/shell/pull.mem with `continue h from 0 to 13 step 2 max_step 2.6`
# appended (the spec's degree 3, 10 x 10, each point at mu = 1 relaxed to
# 0.1, 10 reference updates a solve as in run_pull.sh), --extremum of the
# inner ring's force F_axial_inner_pN (-dE/dh).  The truth: the
# axisymmetric twin (pull_axi.mem, rtol 1e-8) swept at 0.01 nm steps
# around its maximum, the vertex of the parabola through the largest
# value and its neighbours.  Asserted: one extremum row, F_max and h at
# F_max within 3e-4 relative of the twin's (the issue's bound is 1e-3;
# measured 1.2e-4 and 6e-5 on 2026-12-20, the mesh's error, as
# run_pull.sh's 1.1e-4 at h = 10; the former degree 2, 12 x 12 relaxed
# to 0.01 had 6.3e-4 and 2.9e-4), the run passing it (its end at h = 13
# with a smaller force) with status ok.
set -euo pipefail
memc=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
# the shipped spec without its default sweep (a spec has one sweep or one
# continue); its `solver` line (10 fixed updates, mu relaxed to 0.1)
# stays, and the command line below repeats it
grep -v "^sweep " "$src/../../specs/shell/pull.mem" > pullc.mem
echo "continue h from 0 to 13 step 2 max_step 2.6" >> pullc.mem
"$memc" pullc.mem -o pullc
"$memc" "$src/pull_axi.mem" -o pull_axi
./pull_axi -q --no-h5 --sweep z=11:12.6:160 --csv axi.csv
./pullc -q --mesh 10x10 --set mu=1 --updates 10 --updates-fixed --relax mu=0.1 \
  --extremum F_axial_inner_pN --csv cont.csv --h5 cont.h5
/usr/bin/python3 - <<'PY'
import csv, sys, h5py
bad = []
r = list(csv.DictReader(open("axi.csv")))
z = [float(x["z [nm]"]) for x in r]; F = [float(x["F_pN [pN]"]) for x in r]
i = max(range(len(F)), key=lambda k: F[k])
if not 0 < i < len(F) - 1: bad.append("the twin's maximum is not inside the sweep")
x0, x1, x2 = z[i - 1:i + 2]; f0, f1, f2 = F[i - 1:i + 2]
d1, d2 = x1 - x0, x1 - x2
hv = x1 - 0.5 * (d1 * d1 * (f1 - f2) - d2 * d2 * (f1 - f0)) / (d1 * (f1 - f2) - d2 * (f1 - f0))
Fv = (f0 * (hv - x1) * (hv - x2) / ((x0 - x1) * (x0 - x2)) + f1 * (hv - x0) * (hv - x2) / ((x1 - x0) * (x1 - x2))
      + f2 * (hv - x0) * (hv - x1) / ((x2 - x0) * (x2 - x1)))
rows = list(csv.DictReader(open("cont.csv")))
ex = [x for x in rows if x["event"] == "extremum"]
if len(ex) != 1: bad.append("%d extremum rows" % len(ex))
else:
    fs, hs = -float(ex[0]["F_axial_inner_pN"]), float(ex[0]["h"])
    ef, eh = fs / Fv - 1, hs / hv - 1
    print("F_max: shell %.8f pN at h %.6f nm, twin %.8f pN at h %.6f nm; rel %.1e, %.1e"
          % (fs, hs, Fv, hv, ef, eh))
    if abs(ef) > 3e-4 or abs(eh) > 3e-4: bad.append("F_max off")
    for x in rows:
        if x["event"] != "extremum" and -float(x["F_axial_inner_pN"]) > fs:
            bad.append("a row above the located maximum: h %s" % x["h"])
end = rows[-1]
if end["event"] != "end" or float(end["h"]) != 13: bad.append("the last row %s" % end)
print("%d rows, the end at h = %s" % (len(rows), end["h"]))
f = h5py.File("cont.h5", "r")
if f.attrs["status"] != "ok" or len(f["summary/value"]) != len(rows): bad.append("h5")
for b in bad: print("FAIL", b)
sys.exit(1 if bad else 0)
PY
echo "run_pull_cont: all checks passed"
