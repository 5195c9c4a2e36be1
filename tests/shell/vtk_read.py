#!/usr/bin/env python3
"""vtk_read.py H5 PVD SUB -- a shell program's VTK output read back with
VTK itself (python3-vtk9, the library ParaView is built on), against the
HDF5 file the same run wrote: the .pvd (ParaView's collection, XML; VTK
has no reader for it) lists one .vts a step with the step's value; each
.vts, read by vtkXMLStructuredGridReader, has the evaluated grid's
dimensions, its points equal /steps/K/surface, its point data H, K, J and
normal equal the HDF5 datasets (ASCII %.17g: exact), its cell data q
(`incompressible` only) is the element's /steps/K/q on each of the
element's SUB x SUB cells, and the quads' area (vtkCellSizeFilter) is the
HDF5 surface's polygon area computed here independently."""
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np
try:
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
except ImportError as e:
    sys.exit(f"vtk_read: {e}: install python3-vtk9 (bash scripts/setup.sh does)")

h5, pvd, sub = sys.argv[1], sys.argv[2], int(sys.argv[3])
fails = []
sets = ET.parse(pvd).getroot().findall("./Collection/DataSet")
f = h5py.File(h5, "r")
vals = f["summary/value"][:]
if len(sets) != len(vals):
    fails.append("%d data sets in %s, %d steps in %s" % (len(sets), pvd, len(vals), h5))


def quad_area(p):
    """p: [n1+1, n0+1, 3]; the sum of the quads' areas (two triangles)"""
    a, b, c, d = p[:-1, :-1], p[:-1, 1:], p[1:, 1:], p[1:, :-1]
    t1 = np.linalg.norm(np.cross(b - a, c - a), axis=-1)
    t2 = np.linalg.norm(np.cross(c - a, d - a), axis=-1)
    return 0.5 * (t1 + t2).sum()


for k, ds in enumerate(sets):
    g = f["steps/%06d" % k]
    if abs(float(ds.get("timestep")) - vals[k]) > 1e-12 * max(1.0, abs(vals[k])):
        fails.append("step %d: pvd timestep %s, HDF5 value %r" % (k, ds.get("timestep"), vals[k]))
    r = vtk.vtkXMLStructuredGridReader()
    r.SetFileName(os.path.join(os.path.dirname(pvd), ds.get("file")))
    r.Update()
    sg = r.GetOutput()
    surf = g["surface"][:]
    n1, n0 = surf.shape[0] - 1, surf.shape[1] - 1
    if tuple(sg.GetDimensions()) != (n0 + 1, n1 + 1, 1):
        fails.append("step %d: dimensions %s, want %s" % (k, sg.GetDimensions(), (n0 + 1, n1 + 1, 1)))
        continue
    pts = vtk_to_numpy(sg.GetPoints().GetData()).reshape(n1 + 1, n0 + 1, 3)
    err = {"points": np.abs(pts - surf).max()}
    pd = sg.GetPointData()
    for name in ("H", "K", "J", "normal"):
        a = pd.GetArray(name)
        if a is None:
            fails.append("step %d: no point data %s" % (k, name)); continue
        v = vtk_to_numpy(a).reshape(g[name].shape)
        err[name] = np.abs(v - g[name][:]).max()
    if "q" in g:
        a = sg.GetCellData().GetArray("q")
        if a is None:
            fails.append("step %d: no cell data q" % k)
        else:
            q = g["q"][:]
            want = np.repeat(np.repeat(q, sub, axis=0), sub, axis=1)
            err["q"] = np.abs(vtk_to_numpy(a).reshape(n1, n0) - want).max()
    cs = vtk.vtkCellSizeFilter()
    cs.SetInputData(sg)
    cs.SetComputeArea(True)
    cs.Update()
    area = vtk_to_numpy(cs.GetOutput().GetCellData().GetArray("Area")).sum()
    mine = quad_area(surf)
    err["area"] = abs(area / mine - 1)
    print("step %d (%s): %dx%d points, %s" % (k, ds.get("file"), n0 + 1, n1 + 1,
          ", ".join("%s %.1e" % kv for kv in err.items())))
    for name, e in err.items():
        if not e <= (1e-12 if name == "area" else 0.0):
            fails.append("step %d: %s differs by %.3e" % (k, name, e))
for x in fails:
    print("FAIL", x)
sys.exit(1 if fails else 0)
