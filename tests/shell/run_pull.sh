#!/usr/bin/env bash
# run_pull.sh MEMC SRCDIR WORKDIR -- the tether pull from a flat annulus
# (specs/shell/pull.mem, seed Fig. S1 with the inner ring's normal held
# vertical) against its axisymmetric twin (pull_axi.mem, the same energy
# and conditions, memc's collocation at rtol 1e-8):
#   * the twin's force through the inner ring and through the outer ring
#     agree (force balance of the shape, 1e-6 relative);
#   * the flat annulus's energy is sigma pi (ro^2 - ri^2) to 1e-3 (measured
#     3.3e-8 on degree 3, 10 x 10, 9.5e-7 on degree 2, 12 x 12: the
#     reference ring's mean radius is exact, patch.c);
#   * the shell's axial reaction dE/dh of the inner ring against the
#     twin's force at EVERY h = 1 ... 10 nm to 2e-4 relative (the issue's
#     bound is 1e-3): the spec's settings spelled out (degree 3 from the
#     spec, 10 x 10, 1 nm steps, each solved at mu = 1, then relaxed to
#     mu = 0.1 (--relax), 10 reference updates a solve, a fixed count
#     (--updates-fixed: the loop does not converge)); measured 9.8e-5 at
#     1 nm, 7.8e-5 ... 1.1e-4 at 2 ... 10 nm (2026-12-20; the former
#     degree 2, 12 x 12 relaxed to 0.01 had 2.0e-3 at 1 nm and 5.2e-4 to
#     5.9e-4 above; docs/shell.md, "The tether pull");
#   * the HDF5 file of the sweep read back with h5py: status ok, one step
#     a CSV row, /summary equal to the CSV, the ring's evaluated height
#     equal to h, J = 1 and H = 0 on the flat step;
#   * SIGINT between steps: exit 130, @status interrupted, every converged
#     step in the file; a failing step (halved 4 times, then given up):
#     exit 1, @status failed, the converged step kept.
set -euo pipefail
memc=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$memc" "$src/../../specs/shell/pull.mem" -o pull
"$memc" "$src/pull_axi.mem" -o pull_axi
./pull_axi -q --no-h5 --sweep z=0:10:10 --csv axi.csv
./pull -q --mesh 10x10 --set mu=1 --updates 10 --updates-fixed --relax mu=0.1 \
  --sweep h=0:10:10 --csv shell.csv --h5 shell.h5
/usr/bin/python3 - <<'PY'
import csv, math, sys
import h5py
bad = []
axi = {round(float(r["z [nm]"]), 9): r for r in csv.DictReader(open("axi.csv"))}
sh = list(csv.DictReader(open("shell.csv")))
for z, r in axi.items():
    f, fr = float(r["F_pN [pN]"]), float(r["F_rim_pN [pN]"])
    if z > 0 and abs(f / fr - 1) > 1e-6:
        bad.append("twin force balance at z=%g: %g vs %g" % (z, f, fr))
e0 = float(sh[0]["energy"]); ex = 0.1 * math.pi * (20**2 - 2**2)
print("flat energy %.6f, exact %.6f, rel %.1e" % (e0, ex, abs(e0 / ex - 1)))
if abs(e0 / ex - 1) > 1e-3: bad.append("flat energy %g vs %g" % (e0, ex))
for r in sh:
    h = round(float(r["h"]), 9)
    if h == 0 or h not in axi: continue
    fs = -float(r["F_axial_inner_pN"]); fa = float(axi[h]["F_pN [pN]"])
    err = abs(fs / fa - 1)
    print("h %4.1f: shell %.6f pN, twin %.6f pN, rel %.2e" % (h, fs, fa, err))
    if not err < 2e-4: bad.append("force at h=%g: %g vs %g, rel %.2e" % (h, fs, fa, err))
f = h5py.File("shell.h5", "r")
if f.attrs["status"] != "ok" or f.attrs["status_code"] != 0: bad.append("status %s" % f.attrs["status"])
if len(f["steps"]) != len(sh) or f["sweep"].attrs["converged"] != len(sh):
    bad.append("%d steps for %d rows" % (len(f["steps"]), len(sh)))
for col in ("radius_mean_nm", "F_axial_pN", "F_axial_inner_pN", "energy", "newton_its"):
    a = f["summary"][col][:]
    for i, r in enumerate(sh):
        v = float(r[col])
        if abs(a[i] - v) > 1e-9 * max(1, abs(v)): bad.append("summary %s[%d] %r vs %r" % (col, i, a[i], v))
for i, r in enumerate(sh):
    s = f["steps/%06d" % i]
    h = float(r["h"])
    if abs(s.attrs["value"] - h) > 1e-12: bad.append("step %d value" % i)
    zr = s["surface"][0, :, 2]
    if abs(zr - h).max() > 1e-9: bad.append("step %d: ring height %g, want %g" % (i, zr.max(), h))
    if abs(s["par"][list(f["parameters/name"][:]).index(b"h")] - h) > 1e-12: bad.append("step %d par" % i)
s0 = f["steps/000000"]
if abs(s0["J"][:] - 1).max() > 1e-12 or abs(s0["H"][:]).max() > 1e-12:
    bad.append("flat step: J %g, H %g" % (abs(s0["J"][:] - 1).max(), abs(s0["H"][:]).max()))
print("h5: %d steps, surface %s, summary equals the CSV" % (len(f["steps"]), s0["surface"].shape))
for b in bad: print("FAIL", b)
sys.exit(1 if bad else 0)
PY
# SIGINT while a sweep runs: the step being solved finishes, the file is
# closed as interrupted with every converged step
rm -f int.csv
./pull -q --mesh 10x10 --set mu=1 --updates 10 --updates-fixed --sweep h=0:10:10 --csv int.csv --h5 int.h5 &
pid=$!
for i in $(seq 1 600); do
  [ -f int.csv ] && [ "$(wc -l < int.csv)" -ge 3 ] && break
  sleep 0.1
done
kill -INT $pid
set +e; wait $pid; rc=$?; set -e
[ $rc -eq 130 ] || { echo "FAIL: SIGINT gave exit $rc"; exit 1; }
/usr/bin/python3 - <<'PY'
import csv, sys, h5py
rows = list(csv.DictReader(open("int.csv")))
f = h5py.File("int.h5", "r")
n = len(f["steps"])
print("interrupted: %s (%d), %d steps, %d rows" % (f.attrs["status"], f.attrs["status_code"], n, len(rows)))
ok = f.attrs["status"] == "interrupted" and f.attrs["status_code"] == 12 and n == len(rows) and 2 <= n < 11 \
     and len(f["summary/value"]) == n
sys.exit(0 if ok else 1)
PY
# a step that fails (Newton limited to one iteration: step 0, the flat
# state, needs none, step 1 more, also after halving): exit 1, the
# converged step kept, @status failed
set +e
./pull --mesh 10x10 --updates 0 --sweep h=0:10:5 --csv fail.csv --h5 fail.h5 \
  -snes_max_it 1 > /dev/null 2> fail.err
rc=$?
set -e
[ $rc -eq 1 ] && grep -q "error: step 1 of the sweep in h: .*(also after halving the step)" fail.err \
  && [ "$(grep -c 'halving the increment' fail.err)" -eq 4 ] \
  || { echo "FAIL: failing sweep gave $rc"; cat fail.err; exit 1; }
/usr/bin/python3 - <<'PY'
import sys, h5py
f = h5py.File("fail.h5", "r")
sw = f["sweep"].attrs
print("failed run: %s, %d step(s), failed_step %d: %s" % (f.attrs["status"], len(f["steps"]), sw["failed_step"], f.attrs["message"][:60]))
ok = f.attrs["status"] == "failed" and f.attrs["status_code"] == 1 and len(f["steps"]) == 1 \
     and sw["converged"] == 1 and sw["failed_step"] == 1 and "step 1" in f.attrs["message"]
sys.exit(0 if ok else 1)
PY
echo "run_pull: all checks passed"
