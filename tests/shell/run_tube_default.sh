#!/usr/bin/env bash
# run_tube_default.sh MEMC SRCDIR WORKDIR -- the DEFAULT run of the
# shipped 3D tube (specs/shell/tube.mem: `sweep r_p from 20 to 8 steps
# 12` on its 16 x 32 degree-3 mesh), i.e. `./shell_tube` with no options
# but -q, --no-h5 and --csv, against its axisymmetric twin
# (specs/tube.mem, collocation at rtol 1e-8) at each of the 13 radii
# 20, 19, ..., 8 nm: the issue's contract that the two curves compare
# point by point down to 8 nm (seed Fig. S4).  Asserted at every radius:
#   * p_collar, E_bend and F_collar_pN within 2e-4 relative (the issue's
#     bound is 1e-3; measured 2026-12-20: p_collar <= 3.5e-5, E_bend
#     <= 3.6e-5, F_collar <= 3.3e-5; run_tube.sh's 16 x 24 mesh gives
#     p_collar 5.9e-5 at 16 nm and its 8 x 12 mesh about 20x more, order
#     4.5, so a coarser mesh or a wrong kernel fails);
#   * F_axial_pN within 3e-4 of the rest force 2 pi sqrt(sigma kappa) =
#     50.27 pN in absolute terms (it crosses zero near 19 nm, so a
#     relative error means nothing there; measured <= 1.1e-4 x 50.27 pN,
#     16 x 24 gives 2.2e-4 at 16 nm);
#   * the collar ring's mean radius = r_p to 1e-9 (the condition) and the
#     area constraint's error below 1e-8.
set -euo pipefail
memc=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$memc" "$src/specs/shell/tube.mem" -o shell_tube
"$memc" "$src/specs/tube.mem" -o tube
./shell_tube -q --no-h5 --csv shell.csv
./tube --quiet --no-h5 --tol 1e-8 --sweep r_p=20:8:12 --csv axi.csv
/usr/bin/python3 - <<'PY'
import csv, math, sys
sh = list(csv.DictReader(open("shell.csv")))
ax = [{k.split(" ")[0]: v for k, v in r.items()} for r in csv.DictReader(open("axi.csv"))]
if len(sh) != 13 or len(ax) != 13:
    print("FAIL: %d and %d rows, want 13" % (len(sh), len(ax))); sys.exit(1)
f_rest = 2 * math.pi * math.sqrt(320 / (4 * 20**2) * 320)
bad = 0
for s, a in zip(sh, ax):
    rp = float(s["r_p"])
    if abs(rp - float(a["r_p"])) > 1e-12:
        print("FAIL: r_p %s vs %s" % (s["r_p"], a["r_p"])); bad = 1
    line = "r_p %4.1f:" % rp
    for col in ("p_collar", "E_bend", "F_collar_pN", "F_axial_pN"):
        x, y = float(s[col]), float(a[col])
        if col == "F_axial_pN":
            err = abs(x - y) / f_rest
        elif y == 0:
            err = abs(x)
        else:
            err = abs(x / y - 1)
        line += " %s %.2e" % (col, err)
        if not err < (3e-4 if col == "F_axial_pN" else 2e-4):
            print("FAIL %s at r_p = %g: %.6g vs axi %.6g (%.3e)" % (col, rp, x, y, err)); bad = 1
    er = abs(float(s["radius_nm"]) - rp) / rp
    ea = float(s["area_err"])
    line += " | ring %.1e area %.1e" % (er, ea)
    if not (er < 1e-9 and ea < 1e-8):
        print("FAIL condition or area at r_p = %g" % rp); bad = 1
    print(line)
sys.exit(bad)
PY
