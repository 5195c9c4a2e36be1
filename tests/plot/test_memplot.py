#!/usr/bin/env python3
"""plot.memplot: memplot's figures hold exactly the file's data.

usage: test_memplot.py MEMPLOT DATADIR WORKDIR

Runs memplot in-process (its run(..., keep=True) returns the figures) and
reads the artists back: every line's data must equal what h5py reads from
the file (shapes in nm, outputs against the swept value, profiles in
physical units, the tubule's force density recomputed here from its own
formula).  Each image file must exist with FIGSIZE * dpi pixels.  The
command line is run as a user would (the build's memplot): --help, and the
errors for bad input.  No golden images.
"""
import importlib.machinery
import importlib.util
import math
import os
import shutil
import struct
import subprocess
import sys

try:
    import h5py
    import numpy as np
    import matplotlib  # noqa: F401
except ImportError as e:
    sys.exit(f"plot.memplot: {e}: install python3-h5py python3-numpy "
             "python3-matplotlib (bash scripts/setup.sh does)")

MEMPLOT, DATA, WORK = sys.argv[1:4]
FAILS = []


def check(cond, what):
    if not cond:
        FAILS.append(what)
        print("FAIL:", what)


def same(a, b, what, rtol=0, atol=0):
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    ok = a.shape == b.shape and np.allclose(a, b, rtol=rtol, atol=atol, equal_nan=True)
    check(ok, f"{what}: plotted {a.shape} != file {b.shape}"
          + ("" if a.shape != b.shape else f" (max diff {np.nanmax(np.abs(a - b))})"))


def load(path):
    loader = importlib.machinery.SourceFileLoader("memplot", path)
    spec = importlib.util.spec_from_loader("memplot", loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


def png_size(path):
    with open(path, "rb") as fp:
        head = fp.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", head[16:24])


mp = load(MEMPLOT)
TUB = os.path.join(DATA, "tubule.h5")
TUBS = os.path.join(DATA, "tubule_s.h5")
TUBE = os.path.join(DATA, "tube.h5")
if os.path.isdir(WORK):
    shutil.rmtree(WORK)
os.makedirs(WORK)


def lines(fig, ax=None):
    axes = [ax] if ax is not None else fig.axes
    return {l.get_gid(): l for a in axes for l in a.get_lines() if l.get_gid()}


def fig_named(figs, name):
    for p, f in figs.items():
        if os.path.basename(p) == name:
            return f
    raise KeyError(f"{name} not among {sorted(os.path.basename(p) for p in figs)}")


def nsteps(g):
    """Steps in a layout-2 file (docs/output.md): node_offsets has S+1."""
    return len(g["steps/node_offsets"]) - 1


def step_data(f, i, grp=None):
    g = (grp or f)["steps"]
    o = g["node_offsets"][()]
    nodes = slice(o[i], o[i + 1])
    names = [n.decode() if isinstance(n, bytes) else n for n in g["y"].attrs["names"]]
    y = g["y"][nodes]
    pn = [n.decode() if isinstance(n, bytes) else n for n in g["par"].attrs["names"]]
    par = dict(zip(pn, g["par"][i]))
    un = [n.decode() if isinstance(n, bytes) else n for n in g["unknowns"].attrs["names"]]
    unk = dict(zip(un, g["unknowns"][i]))
    return {n: y[:, j] for j, n in enumerate(names)}, par, unk, g["t"][nodes]


def check_sizes(figs, dpi):
    for path in figs:
        base = os.path.basename(path)
        kind = "shapes" if "shapes" in base else "profiles" if "profiles" in base else "curve"
        w, h = mp.FIGSIZE[kind]
        check(png_size(path) == (round(w * dpi), round(h * dpi)),
              f"{base}: PNG size {png_size(path)} != {(round(w * dpi), round(h * dpi))}")


# ---------------------------------------------------------------- the sweep
with h5py.File(TUB, "r") as f:
    S = nsteps(f)
    outs = list(f["outputs/name"].asstr()[()])
    units = dict(zip(outs, f["outputs/unit"].asstr()[()]))
    value = f["summary/value"][()]
    par_unit = f["sweep"].attrs["unit"]
    out = os.path.join(WORK, "tubule")
    figs = mp.run([TUB, "-o", out, "-q"], keep=True)
    names = sorted(os.path.basename(p) for p in figs)
    want = sorted(["shapes.png", "profiles.png"] + [f"curve_{o}.png" for o in outs])
    check(names == want, f"files written {names} != {want}")
    for p in figs:
        check(os.path.isfile(p) and os.path.getsize(p) > 1000, f"{p} not written")
    check_sizes(figs, 100)

    # shapes: the default steps, each (r, z) = R0 (x, y), mirrored
    k = math.ceil((S - 1) / 8)
    exp = sorted(set(range(0, S, k)) | {0, S - 1})
    fig = fig_named(figs, "shapes.png")
    ls = lines(fig)
    got = sorted(int(g[4:]) for g in ls if g.startswith("step") and "mirror" not in g)
    check(got == exp, f"default shape steps {got} != {exp}")
    for i in exp:
        y, par, unk, t = step_data(f, i)
        R0 = par["R0"]
        same(ls[f"step{i}"].get_xdata(), R0 * y["x"], f"shape {i} r")
        same(ls[f"step{i}"].get_ydata(), R0 * y["y"], f"shape {i} z")
        same(ls[f"step{i}-mirror"].get_xdata(), -R0 * y["x"], f"shape {i} mirror r")
    ax = fig.axes[0]
    check(ax.get_xlabel() == "r [nm]" and ax.get_ylabel() == "z [nm]",
          f"shape labels {ax.get_xlabel()!r} {ax.get_ylabel()!r}")
    check(ax.get_aspect() == 1.0, f"shape aspect {ax.get_aspect()} is not equal")

    # curves: every output against the swept value, units from the file
    for o in outs:
        fig = fig_named(figs, f"curve_{o}.png")
        ax = fig.axes[0]
        l = lines(fig)["sweep"]
        same(l.get_xdata(), value, f"curve {o} x")
        same(l.get_ydata(), f["summary"][o][()], f"curve {o} y")
        check(ax.get_xlabel() == f"r_p [{par_unit}]", f"curve {o} xlabel {ax.get_xlabel()!r}")
        wl = o + (f" [{units[o]}]" if units[o] else "")
        check(ax.get_ylabel() == wl, f"curve {o} ylabel {ax.get_ylabel()!r} != {wl!r}")

    # profiles: H = h/R0, tension = lam kappa/R0^2, the force densities of
    # the tubule's lets, recomputed here: f_p = -p_c window(alpha, a_bp -
    # a_rad, a_bp, g) kappa/R0^3, f_ax = F_a (1 - step(alpha, a_ax, g))/a_ax
    fig = fig_named(figs, "profiles.png")
    axes = {a.get_gid(): a for a in fig.axes if a.get_gid()}
    check(sorted(axes) == ["profile-H", "profile-f_ax", "profile-f_p", "profile-tension"],
          f"profile panels {sorted(axes)}")
    for i in exp:
        y, par, unk, t = step_data(f, i)
        R0, kap, g_ = par["R0"], par["kappa"], par["g"]
        win = 0.5 * (np.tanh(g_ * (t - (par["a_bp"] - par["a_rad"]))) - np.tanh(g_ * (t - par["a_bp"])))
        stp = 0.5 * (1 + np.tanh(g_ * (t - par["a_ax"])))
        ref = {"profile-H": y["h"] / R0,
               "profile-tension": y["lam"] * kap / R0 ** 2,
               "profile-f_p": -unk["p_c"] * win * kap / R0 ** 3,
               "profile-f_ax": unk["F_a"] * (1 - stp) / par["a_ax"] * kap / R0 ** 3}
        for key, r in ref.items():
            l = lines(fig, axes[key])[f"step{i}"]
            same(l.get_xdata(), t, f"profile {key} step {i} alpha")
            same(l.get_ydata(), r, f"profile {key} step {i}", rtol=1e-12, atol=1e-15)
    check(axes["profile-f_p"].get_ylabel().endswith("[pN/nm^2]"), "f_p unit")
    check(axes["profile-tension"].get_ylabel().endswith("[pN/nm]"), "tension unit")
    import matplotlib.pyplot as plt
    plt.close("all")

    # --steps, --dpi, a custom curve, --overlay
    figs = mp.run([TUB, "-o", out + "_sel", "-q", "--steps", "0,5:9:2,-1",
                   "--plots", "shapes", "--dpi", "50"], keep=True)
    ls = lines(fig_named(figs, "shapes.png"))
    got = sorted(int(g[4:]) for g in ls if g.startswith("step") and "mirror" not in g)
    check(got == [0, 5, 7, 9, S - 1], f"--steps 0,5:9:2,-1 gave {got}")
    check_sizes(figs, 50)
    figs = mp.run([TUB, "-o", out + "_xy", "-q", "--plots", "none", "--x", "radius_nm",
                   "--y", "F_collar_pN", "--overlay", TUBS], keep=True)
    check([os.path.basename(p) for p in figs] == ["curve_F_collar_pN_vs_radius_nm.png"],
          f"custom curve files {list(figs)}")
    ls = lines(next(iter(figs.values())))
    same(ls["sweep"].get_xdata(), f["summary/radius_nm"][()], "custom x")
    same(ls["sweep"].get_ydata(), f["summary/F_collar_pN"][()], "custom y")
    with h5py.File(TUBS, "r") as f2:
        same(ls["overlay0-sweep"].get_xdata(), f2["summary/radius_nm"][()], "overlay x")
        same(ls["overlay0-sweep"].get_ydata(), f2["summary/F_collar_pN"][()], "overlay y")
    check(ls["overlay0-sweep"].get_label() == "tubule_s.h5 (sigma = 0.25 pN/nm)",
          f"overlay label {ls['overlay0-sweep'].get_label()!r}")
    check(ls["sweep"].get_label() == "tubule.h5 (sigma = 0.2 pN/nm)",
          f"main label {ls['sweep'].get_label()!r}")
    check_sizes(figs, 100)

    # the stage: its own steps and summary
    figs = mp.run([TUB, "-o", out + "_stage", "-q", "--stage", "pull",
                   "--plots", "curves,shapes"], keep=True)
    pull = f["stages/pull"]
    fig = fig_named(figs, "pull_curve_F_axial_pN.png")
    same(lines(fig)["sweep"].get_xdata(), pull["summary/value"][()], "stage x")
    same(lines(fig)["sweep"].get_ydata(), pull["summary/F_axial_pN"][()], "stage y")
    ls = lines(fig_named(figs, "pull_shapes.png"))
    y, par, unk, t = step_data(f, nsteps(pull) - 1, pull)
    same(ls[f"step{nsteps(pull) - 1}"].get_ydata(), par["R0"] * y["y"], "stage shape")
    plt.close("all")

# ---------------------------------------------------- a continuation (folds)
with h5py.File(TUBE, "r") as f:
    br = f["summary/branch"][()]
    ev = f["summary/event"][()]
    check(set(br) == {0, 1, 2}, f"tube.h5 should have segments 0,1,2: {set(br)}")
    figs = mp.run([TUBE, "-o", os.path.join(WORK, "tube"), "-q"], keep=True)
    check_sizes(figs, 100)
    fig = fig_named(figs, "curve_F_collar_pN.png")
    ls = lines(fig)
    x, y = f["summary/value"][()], f["summary/F_collar_pN"][()]
    for b in sorted(set(br)):
        idx = np.flatnonzero(br == b)
        if idx[0] > 0:
            idx = np.concatenate(([idx[0] - 1], idx))
        l = ls[f"branch{b}"]
        same(l.get_xdata(), x[idx], f"branch {b} x")
        same(l.get_ydata(), y[idx], f"branch {b} y")
        want = "--" if b % 2 else "-"
        check(l.get_linestyle() == want, f"branch {b} linestyle {l.get_linestyle()} != {want}")
    for kind, name in ((1, "fold"), (3, "extremum"), (4, "end")):
        idx = np.flatnonzero(ev == kind)
        l = ls[f"events-{name}"]
        same(l.get_xdata(), x[idx], f"{name} markers x")
        same(l.get_ydata(), y[idx], f"{name} markers y")
    ls = lines(fig_named(figs, "shapes.png"))
    got = {int(g[4:]) for g in ls if g.startswith("step") and "mirror" not in g}
    folds = set(int(i) for i in np.flatnonzero(ev))
    check(folds <= got, f"event points {sorted(folds - got)} missing from the shapes")
    plt.close("all")

# ------------------------------------- a single solve; a non-membrane file
figs = mp.run([os.path.join(DATA, "single.h5"), "-o", os.path.join(WORK, "single"), "-q"])
check(sorted(os.path.basename(p) for p in figs) == ["profiles.png", "shapes.png"],
      f"single solve: {sorted(figs)} (no curves)")
LIN = os.path.join(DATA, "lin.h5")
with h5py.File(LIN, "r") as f:
    figs = mp.run([LIN, "-o", os.path.join(WORK, "lin"), "-q"], keep=True)
    lo = list(f["outputs/name"].asstr()[()])
    check(sorted(os.path.basename(p) for p in figs) == sorted(f"curve_{o}.png" for o in lo),
          f"lin.h5: only curves: {sorted(figs)}")
    for o in lo:
        l = lines(fig_named(figs, f"curve_{o}.png"))["sweep"]
        same(l.get_xdata(), f["summary/value"][()], f"lin {o} x")
        same(l.get_ydata(), f["summary"][o][()], f"lin {o} y")
    import matplotlib.pyplot as plt
    plt.close("all")

# ----------------------------------------------------------- vector formats
for fmt, magic in (("svg", b"<?xml"), ("pdf", b"%PDF")):
    figs = mp.run([TUB, "-o", os.path.join(WORK, fmt), "-q", "--format", fmt,
                   "--plots", "shapes"])
    p = os.path.join(WORK, fmt, f"shapes.{fmt}")
    check(os.path.isfile(p) and open(p, "rb").read(8).startswith(magic), f"{p} is not a {fmt}")

# ----------------------------------------- the command line, as users run it
def cli(*args, cwd=None):
    r = subprocess.run([MEMPLOT, *args], capture_output=True, text=True, cwd=cwd)
    return r.returncode, r.stdout, r.stderr


rc, o, e = cli("--help")
check(rc == 0 and "--overlay" in o and "--vtk" in o and "--steps" in o, f"--help: {rc} {e}")
rc, o, e = cli(TUB, "--format", "jpg")
check(rc == 2 and all(c in e for c in ("png", "svg", "pdf")), f"--format jpg: {rc} {e!r}")
bad = os.path.join(WORK, "notes.h5")
with open(bad, "w") as fp:
    fp.write("not hdf5\n")
rc, o, e = cli(bad)
check(rc == 2 and "not a memc HDF5 file" in e and "Traceback" not in e, f"text file: {rc} {e!r}")
other = os.path.join(WORK, "other.h5")
with h5py.File(other, "w") as g:
    g["x"] = [1, 2, 3]
rc, o, e = cli(other)
check(rc == 2 and "not a memc output file" in e, f"foreign HDF5: {rc} {e!r}")
rc, o, e = cli(os.path.join(WORK, "missing.h5"))
check(rc == 2 and "no such file" in e, f"missing file: {rc} {e!r}")
rc, o, e = cli(TUB, "--x", "nope", "--y", "E_bend", "-o", os.path.join(WORK, "x"))
check(rc == 2 and "valid choices" in e and "radius_nm" in e and "value" in e, f"--x nope: {e!r}")
rc, o, e = cli(TUB, "--x", "radius_nm", "-o", os.path.join(WORK, "x"))
check(rc == 2 and "--x and --y" in e, f"--x alone: {e!r}")
rc, o, e = cli(TUB, "--steps", "999", "-o", os.path.join(WORK, "x"))
check(rc == 2 and f"0..{S - 1}" in e, f"--steps 999: {e!r}")
rc, o, e = cli(TUB, "--steps", "abc", "-o", os.path.join(WORK, "x"))
check(rc == 2 and "valid" in e, f"--steps abc: {e!r}")
rc, o, e = cli(TUB, "--steps", "0:9:x", "-o", os.path.join(WORK, "x"))
check(rc == 2 and "stride" in e and "Traceback" not in e, f"--steps 0:9:x: {e!r}")
rc, o, e = cli(TUB, "--every", "0", "-o", os.path.join(WORK, "x"))
check(rc == 2 and "--every" in e and "Traceback" not in e, f"--every 0: {e!r}")
rc, o, e = cli(TUB, "--plots", "pictures", "-o", os.path.join(WORK, "x"))
check(rc == 2 and "shapes, curves, profiles" in e, f"--plots pictures: {e!r}")
rc, o, e = cli(TUB, "--stage", "push", "-o", os.path.join(WORK, "x"))
check(rc == 2 and "valid choices: pull" in e, f"--stage push: {e!r}")
rc, o, e = cli(TUBE, "--stage", "pull", "-o", os.path.join(WORK, "x"))
check(rc == 2 and "no stages" in e, f"--stage on a file without stages: {e!r}")
rc, o, e = cli(LIN, "--plots", "shapes", "-o", os.path.join(WORK, "x"))
check(rc == 2 and "no x and y" in e, f"shapes of lin.h5: {e!r}")
rc, o, e = cli(LIN, "--vtk", "-o", os.path.join(WORK, "x"))
check(rc == 2 and "no x and y" in e, f"--vtk of lin.h5: {e!r}")
# the default folder is next to the file: <stem>_plots
shutil.copy(TUBS, os.path.join(WORK, "run2.h5"))
rc, o, e = cli("run2.h5", "--plots", "shapes", cwd=WORK)
p = os.path.join(WORK, "run2_plots", "shapes.png")
check(rc == 0 and os.path.isfile(p) and png_size(p) == (800, 800), f"default folder: {rc} {e!r}")
check(o.strip() == p, f"memplot lists the files it writes: {o!r}")

if FAILS:
    print(f"plot.memplot: {len(FAILS)} failure(s)")
    sys.exit(1)
print("plot.memplot: all checks passed")
