#!/usr/bin/env bash
# run_tube.sh MEMC SRCDIR WORKDIR -- the shipped 3D tube (specs/shell/
# tube.mem) against its axisymmetric twin (specs/tube.mem), both built by
# this memc: a sweep of the collar radius r_p = 20, 16, 12 nm (degree 3,
# 16 x 24 elements, graded along) against ./tube's sweep at rtol 1e-8.
# Asserted: p_collar, E_bend and F_axial_pN to 1e-3 relative (p_collar at
# rest: |p| < 1e-6 pN/nm^2), the collar ring's mean radius = r_p to 1e-9
# (the condition), the area constraint's error (max |mean J0 - 1| an
# element) below 1e-8; the rest state's axial force 2 pi sqrt(sigma kappa)
# with sigma = kappa/(4 R0^2), 50.265 pN, to 1e-3; the stiffness at 16 nm
# (seed Fig. S4C: the central difference of p_collar) to 1e-3; and the
# observed order of the three errors from 8 x 12 to 16 x 24 at r_p = 16
# and 12 nm within [3.5, 5.5] (degree 3: the a priori p + 1 = 4; measured
# 4.2-4.7 on this pair, 4.0-4.1 from 16 x 24 to 32 x 48, docs/shell.md).
# Also the area multiplier q (HDF5 and VTK, below) and the VTK files read
# back with VTK's reader against the HDF5 file (vtk_read.py).
set -euo pipefail
memc=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$memc" "$src/specs/shell/tube.mem" -o shell_tube
"$memc" "$src/specs/tube.mem" -o tube
./shell_tube -q --mesh 16x24 --sweep r_p=20:12:2 --csv shell.csv --h5 shell.h5 --vtk v
./shell_tube -q --mesh 8x12 --sweep r_p=20:12:2 --csv coarse.csv
./tube --quiet --no-h5 --tol 1e-8 --sweep r_p=20:12:2 --csv axi.csv
/usr/bin/python3 - <<'PY'
import csv, math, sys
sh = list(csv.DictReader(open("shell.csv")))
ax = [{k.split(" ")[0]: v for k, v in r.items()} for r in csv.DictReader(open("axi.csv"))]
bad = 0
if len(sh) != 3 or len(ax) != 3:
    print("FAIL: %d and %d rows, want 3" % (len(sh), len(ax))); sys.exit(1)
for s, a in zip(sh, ax):
    rp = float(s["r_p"])
    if abs(rp - float(a["r_p"])) > 1e-12:
        print("FAIL: r_p %s vs %s" % (s["r_p"], a["r_p"])); bad = 1
    line = "r_p %4.1f:" % rp
    for col in ("p_collar", "E_bend", "F_axial_pN"):
        x, y = float(s[col]), float(a[col])
        if col == "p_collar" and y == 0:
            err, tol = abs(x), 1e-6
        else:
            err, tol = abs(x / y - 1), 1e-3
        line += " %s %.6g (axi %.6g, %s %.1e)" % (col, x, y,
                "abs" if tol == 1e-6 else "rel", err)
        if not err < tol:
            print("FAIL %s at r_p = %g: %.3e" % (col, rp, err)); bad = 1
    print(line)
    er = abs(float(s["radius_nm"]) - rp) / rp
    ea = float(s["area_err"])
    print("   collar radius - r_p %.1e, area error %.1e" % (er, ea))
    if not (er < 1e-9 and ea < 1e-8):
        print("FAIL condition or area at r_p = %g" % rp); bad = 1
f0 = float(sh[0]["F_axial_pN"]); f_exact = 2 * math.pi * math.sqrt(320 / (4 * 20**2) * 320)
print("rest: F_axial %.6f pN vs 2 pi sqrt(sigma kappa) %.6f (rel %.1e)" % (f0, f_exact, abs(f0 / f_exact - 1)))
if not abs(f0 / f_exact - 1) < 1e-3:
    print("FAIL rest-state axial force"); bad = 1
# Fig. S4C, the stiffness d p_collar / d r_p at 16 nm: the shell's central
# difference over the sweep against ./tube's `stiffness` output (its own
# central difference on the same sweep)
st = (float(sh[2]["p_collar"]) - float(sh[0]["p_collar"])) / (float(sh[2]["r_p"]) - float(sh[0]["r_p"]))
sa = float(ax[1]["stiffness"])
print("stiffness at 16 nm: %.7g pN/nm^3 (axi %.7g, rel %.1e)" % (st, sa, abs(st / sa - 1)))
if not abs(st / sa - 1) < 1e-3:
    print("FAIL stiffness"); bad = 1
# the area multiplier q (the HDF5 file's /steps/K/q, one value an element,
# [along x around]) is the membrane tension: uniform around the axis, at
# rest kappa/(4 R0^2) = 0.2 pN/nm, and on the collar ring's elements
# ./tube's `tension` (lambda at the collar plane); measured 2026-12-20:
# spread around 6e-13, 3.5e-5 at rest, 7.1e-5 and 1.3e-4 at 16 and 12 nm.
# The VTK files carry the same q as cell data, sub x sub cells an element.
import h5py
import numpy as np
import xml.etree.ElementTree as ET
with h5py.File("shell.h5", "r") as f:
    for k, a in enumerate(ax):
        q = f["steps/%06d/q" % k][:]
        spread = float(np.ptp(q, axis=1).max())
        lam = float(a["tension"])
        e = abs(q[0].mean() / lam - 1)
        print("q at r_p %s: collar ring %.8g (axi tension %.8g, rel %.1e), spread around %.1e"
              % (a["r_p"], q[0].mean(), lam, e, spread))
        if q.shape != (24, 16) or not (spread < 1e-9 and e < 1e-3):
            print("FAIL q at step %d: shape %s, spread %.1e, rel %.1e" % (k, q.shape, spread, e)); bad = 1
        piece = ET.parse("v_%d.vts" % k).getroot().find("./StructuredGrid/Piece")
        cq = [float(t) for t in piece.find("./CellData/DataArray[@Name='q']").text.split()]
        n0, n1 = 16 * 4, 24 * 4
        want = [q[j // 4, i // 4] for j in range(n1) for i in range(n0)]
        if len(cq) != len(want) or max(abs(x - y) for x, y in zip(cq, want)) > 1e-15:
            print("FAIL: v_%d.vts's cell data q (%d values) is not the HDF5 file's" % (k, len(cq))); bad = 1
co = list(csv.DictReader(open("coarse.csv")))
for s, c, a in list(zip(sh, co, ax))[1:]:
    line = "order at r_p %4.1f:" % float(s["r_p"])
    for col in ("p_collar", "E_bend", "F_axial_pN"):
        y = float(a[col])
        e1, e2 = abs(float(c[col]) - y), abs(float(s[col]) - y)
        order = math.log2(e1 / e2)
        line += " %s %.2f" % (col, order)
        if not 3.5 <= order <= 5.5:
            print("FAIL order of %s at r_p = %s: %.2f" % (col, s["r_p"], order)); bad = 1
    print(line)
sys.exit(bad)
PY
# the VTK files of the 16 x 24 sweep read back with VTK itself (what
# ParaView reads) against the same run's HDF5 file: points, H, K, J,
# normal, the cell data q, the quads' area (tests/shell/vtk_read.py)
/usr/bin/python3 "$src/tests/shell/vtk_read.py" shell.h5 v.pvd 4
