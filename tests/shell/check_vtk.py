#!/usr/bin/env python3
"""check_vtk.py DIR -- read back the .pvd and .vts that cylinder_test
wrote in DIR with Python's own XML parser (independent of the writer):
the collection lists two steps; each grid has (n0+1) x (n1+1) points, the
periodic seam repeated; the rest state (step 1) is the tube of radius
sqrt(kappa/(4 sigma)) = 7.0711 nm with H = -1/(2R) and a horizontal
normal; the reference (step 0) is the 9 nm spline cylinder, J = 1."""
import math
import os
import sys
import xml.etree.ElementTree as ET

d = sys.argv[1]
fails = []
pvd = ET.parse(os.path.join(d, "shell_cylinder.pvd")).getroot()
sets = pvd.findall("./Collection/DataSet")
if [float(s.get("timestep")) for s in sets] != [0.0, 1.0]:
    fails.append("pvd: timesteps %s" % [s.get("timestep") for s in sets])
R = math.sqrt(20 / (4 * 0.1))


def arrays(path):
    root = ET.parse(path).getroot()
    piece = root.find("./StructuredGrid/Piece")
    ext = [int(v) for v in piece.get("Extent").split()]
    out = {}
    for a in piece.iter("DataArray"):
        vals = [float(v) for v in a.text.split()]
        nc = int(a.get("NumberOfComponents", "1"))
        out[a.get("Name") or "Points"] = [vals[i:i + nc] for i in range(0, len(vals), nc)]
    return ext, out


for s in sets:
    step = float(s.get("timestep"))
    ext, a = arrays(os.path.join(d, s.get("file")))
    n0, n1 = ext[1] + 1, ext[3] + 1
    pts = a["Points"]
    if len(pts) != n0 * n1 or n0 != 32 * 4 + 1 or n1 != 3 * 4 + 1:
        fails.append("step %g: %d points for extent %s" % (step, len(pts), ext))
        continue
    for j in range(n1):
        p, q = pts[j * n0], pts[j * n0 + n0 - 1]
        if max(abs(p[k] - q[k]) for k in range(3)) > 1e-12:
            fails.append("step %g: seam not closed at row %d" % (step, j))
    r = [math.hypot(p[0], p[1]) for p in pts]
    if step == 1:
        err = max(abs(x - R) for x in r) / R
        herr = max(abs(h[0] + 1 / (2 * R)) for h in a["H"]) * 2 * R
        nz = max(abs(n[2]) for n in a["normal"])
        print("rest state: max |r - R|/R %.2e, max |H + 1/(2R)| 2R %.2e, max |nz| %.1e" % (err, herr, nz))
        # H is a second derivative: pointwise it converges as h^(p-1) (3e-3
        # here, degree 3 with 32 elements around), the radius as h^(p+1)
        if not (err < 1e-5 and herr < 1e-2 and nz < 1e-4):
            fails.append("rest state: radius %.2e, H %.2e, nz %.2e" % (err, herr, nz))
    else:
        jerr = max(abs(j[0] - 1) for j in a["J"])
        print("reference: radius %.7f..%.7f, max |J - 1| %.1e" % (min(r), max(r), jerr))
        # the spline circle's mean radius is the surface's (patch.c): what
        # is left is its oscillation, O(h^(p+1)) (2e-6 relative here, degree
        # 3, 32 around)
        if not (abs(min(r) - 9) < 3e-5 and abs(max(r) - 9) < 3e-5 and jerr < 1e-12):
            fails.append("reference: radius %.4f..%.4f, J %.2e" % (min(r), max(r), jerr))
for f in fails:
    print("FAIL " + f)
print("check_vtk: %s" % ("all checks passed" if not fails else "%d failures" % len(fails)))
sys.exit(1 if fails else 0)
