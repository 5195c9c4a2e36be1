#!/usr/bin/env python3
"""plot.vtk: memplot --vtk read back with VTK (the library ParaView is
built on; Debian python3-vtk9).

usage (under xvfb-run, see run_vtk.sh): test_vtk.py MEMPLOT DATADIR WORKDIR

For the selected steps of the tubule: the point count is N * segments, the
cell count (N - phases) * segments, every point data range equals the
range of the HDF5 values (H = h/R0, H_R0 = h, tension = lam kappa/R0^2,
height = z), the largest radius is R0 max(x), and the surface area of the
quads is 2 pi R0^2 (alpha_end - alpha_start) to 1e-3 (alpha is the area
over 2 pi R0^2).  The .pvd lists every step of a run written whole.  One
offscreen screenshot is rendered and must not be blank.
"""
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

try:
    import h5py
    import numpy as np
except ImportError as e:
    sys.exit(f"plot.vtk: {e}: install python3-h5py python3-numpy (bash scripts/setup.sh)")
try:
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
except ImportError as e:
    sys.exit(f"plot.vtk: {e}: install the Debian package python3-vtk9 "
             "(bash scripts/setup.sh does)")

MEMPLOT, DATA, WORK = sys.argv[1:4]
FAILS = []


def check(cond, what):
    if not cond:
        FAILS.append(what)
        print("FAIL:", what)


if os.path.isdir(WORK):
    shutil.rmtree(WORK)
os.makedirs(WORK)
TUB = os.path.join(DATA, "tubule.h5")
SEG = 128
out = os.path.join(WORK, "tubule")
r = subprocess.run([MEMPLOT, TUB, "--vtk", "--steps", "0,30,-1", "--segments", str(SEG),
                    "-o", out], capture_output=True, text=True)
check(r.returncode == 0, f"memplot --vtk: {r.returncode} {r.stderr}")
written = r.stdout.split()
check(written[-1].endswith("tubule.pvd"), f"no .pvd among {written}")


def read(path):
    rd = vtk.vtkXMLUnstructuredGridReader()
    rd.SetFileName(path)
    rd.Update()
    return rd.GetOutput()


def area(grid):
    s = vtk.vtkDataSetSurfaceFilter()
    s.SetInputData(grid)
    t = vtk.vtkTriangleFilter()
    t.SetInputConnection(s.GetOutputPort())
    m = vtk.vtkMassProperties()
    m.SetInputConnection(t.GetOutputPort())
    m.Update()
    return m.GetSurfaceArea()


with h5py.File(TUB, "r") as f:
    S = len(f["steps/node_offsets"]) - 1
    for i in (0, 30, S - 1):
        path = os.path.join(out, "vtk", f"step_{i:06d}.vtu")
        check(os.path.isfile(path), f"{path} missing")
        grid = read(path)
        g = f["steps"]  # layout 2: step i owns nodes o[i]:o[i+1]
        o = g["node_offsets"][()]
        nodes = slice(o[i], o[i + 1])
        y = g["y"][nodes]
        names = list(g["y"].attrs["names"])
        col = {n if isinstance(n, str) else n.decode(): y[:, j] for j, n in enumerate(names)}
        pn = [n if isinstance(n, str) else n.decode() for n in g["par"].attrs["names"]]
        par = dict(zip(pn, g["par"][i]))
        t = g["t"][nodes]
        N = len(t)
        m = len(g["phase_offsets"][i]) - 1
        R0, kap = par["R0"], par["kappa"]
        check(grid.GetNumberOfPoints() == N * SEG,
              f"step {i}: {grid.GetNumberOfPoints()} points != N*segments = {N * SEG}")
        check(grid.GetNumberOfCells() == (N - m) * SEG,
              f"step {i}: {grid.GetNumberOfCells()} cells != {(N - m) * SEG}")
        pd = grid.GetPointData()
        want = {"H": col["h"] / R0, "H_R0": col["h"], "tension": col["lam"] * kap / R0 ** 2,
                "height": R0 * col["y"], "r": R0 * col["x"], "alpha": t}
        for k, v in want.items():
            a = pd.GetArray(k)
            check(a is not None, f"step {i}: no point data {k}")
            if a is None:
                continue
            lo, hi = a.GetRange()
            ok = np.isclose(lo, v.min(), rtol=1e-12, atol=1e-15) and \
                np.isclose(hi, v.max(), rtol=1e-12, atol=1e-15)
            check(ok, f"step {i}: {k} range {lo, hi} != file {v.min(), v.max()}")
        for k in ("f_p", "f_ax"):
            check(pd.GetArray(k) is not None, f"step {i}: no force density {k}")
        pts = vtk_to_numpy(grid.GetPoints().GetData())
        rad = np.hypot(pts[:, 0], pts[:, 1])
        check(np.isclose(rad.max(), R0 * col["x"].max(), rtol=1e-12),
              f"step {i}: max radius {rad.max()} != R0 max x {R0 * col['x'].max()}")
        check(np.isclose(pts[:, 2].max(), R0 * col["y"].max(), rtol=1e-12), f"step {i}: max z")
        A = area(grid)
        A0 = 2 * np.pi * R0 ** 2 * (t[-1] - t[0])
        check(abs(A / A0 - 1) < 1e-3,
              f"step {i}: surface area {A} nm^2 != 2 pi R0^2 alpha range {A0} (rel {A / A0 - 1:.2e})")
        print(f"step {i}: {N * SEG} points, area {A:.6g} nm^2 vs {A0:.6g} (rel {A / A0 - 1:.1e})")

    # the collection over the selected steps
    pvd = ET.parse(os.path.join(out, "tubule.pvd")).getroot()
    ds = pvd.findall("./Collection/DataSet")
    check([d.get("timestep") for d in ds] == ["0", "30", str(S - 1)],
          f"pvd timesteps {[d.get('timestep') for d in ds]}")
    for d in ds:
        check(os.path.isfile(os.path.join(out, d.get("file"))), f"pvd names {d.get('file')}")

# a whole run: every step in the collection
tube = os.path.join(DATA, "tube.h5")
r = subprocess.run([MEMPLOT, tube, "--vtk", "--segments", "8", "-q", "-o",
                    os.path.join(WORK, "tube")], capture_output=True, text=True)
check(r.returncode == 0, f"memplot --vtk tube: {r.stderr}")
with h5py.File(tube, "r") as f:
    S = len(f["steps/node_offsets"]) - 1
ds = ET.parse(os.path.join(WORK, "tube", "tube.pvd")).getroot().findall("./Collection/DataSet")
check(len(ds) == S, f"tube.pvd lists {len(ds)} steps, the file has {S}")
check(all(os.path.isfile(os.path.join(WORK, "tube", d.get("file"))) for d in ds), "tube vtu files")

# one offscreen screenshot, coloured by H R0, must not be blank
grid = read(os.path.join(out, "vtk", f"step_{30:06d}.vtu"))
grid.GetPointData().SetActiveScalars("H_R0")
mapper = vtk.vtkDataSetMapper()
mapper.SetInputData(grid)
mapper.SetScalarRange(grid.GetPointData().GetArray("H_R0").GetRange())
actor = vtk.vtkActor()
actor.SetMapper(mapper)
ren = vtk.vtkRenderer()
ren.AddActor(actor)
ren.SetBackground(1, 1, 1)
ren.ResetCamera()
ren.GetActiveCamera().Elevation(-60)
ren.ResetCamera()
win = vtk.vtkRenderWindow()
win.SetOffScreenRendering(1)
win.AddRenderer(ren)
win.SetSize(400, 300)
win.Render()
grab = vtk.vtkWindowToImageFilter()
grab.SetInput(win)
grab.Update()
img = grab.GetOutput()
w, h, _ = img.GetDimensions()
px = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)[:, :, :3]
png = os.path.join(WORK, "screenshot.png")
wr = vtk.vtkPNGWriter()
wr.SetFileName(png)
wr.SetInputConnection(grab.GetOutputPort())
wr.Write()
frac = float(np.mean(np.any(px != 255, axis=2)))
ncol = len(np.unique(px.reshape(-1, 3), axis=0))
print(f"screenshot {png}: {w}x{h}, {frac:.1%} non-background, {ncol} colours")
check((w, h) == (400, 300), f"screenshot size {(w, h)}")
check(frac > 0.02 and ncol > 20, f"the screenshot is blank ({frac:.1%} drawn, {ncol} colours)")
check(os.path.getsize(png) > 1000, "screenshot PNG not written")

if FAILS:
    print(f"plot.vtk: {len(FAILS)} failure(s)")
    sys.exit(1)
print("plot.vtk: all checks passed")
