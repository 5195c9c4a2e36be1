#!/usr/bin/env bash
# run_cap.sh MEMC SRCDIR WORKDIR -- the shipped 3D cap's DEFAULT run
# (specs/shell/cap.mem; `./shell_cap` alone) against its axisymmetric twin
# (specs/cap.mem with x_pole = r_h/R0 = 0.05, the same hole), both built
# by this memc: the sweep of the collar radius r_p = 20, 16, 12, 8 nm
# (degree 3, the spec's 12 x 32, and 9 x 24 elements by --mesh, 3/4 of
# it in both directions) against ./cap's sweep at rtol 1e-8 (1e-10
# changes nothing at these digits).  Asserted at 12 x 32: p_collar at 16,
# 12 and 8 nm, E_bend and the hole's height at all four, within 1e-3
# relative of ./cap (measured 2026-12-20: p_collar 1.1e-4, 9.2e-5,
# 5.6e-4; E_bend <= 6.2e-5; height <= 2.7e-5; the old 12 x 24 mesh gives
# p_collar 1.4e-3 at 8 nm and fails); at rest (20 nm) p_collar is the
# hole's small pressure (0.0093 pN/nm^2, not 0: the area 2 pi R0^2 with a
# hole is not a hemisphere), asserted to 1e-3 of p_collar at 16 nm
# (measured 1.2e-4); the rim's mean radius = r_p to 1e-9, the area
# constraint's error < 1e-8; and the observed order of the p_collar and
# E_bend errors from 9 x 24 to 12 x 32 at 16, 12 and 8 nm within
# [3.3, 5.5] (degree 3: p + 1 = 4; measured 3.5-4.3).
set -euo pipefail
memc=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$memc" "$src/specs/shell/cap.mem" -o shell_cap
"$memc" "$src/specs/cap.mem" -o cap
# the spec's DEFAULT run (`mesh degree 3 elements 12 x 32`, `solver updates
# = 40`, strict, `sweep r_p from 20 to 8 steps 3`): no options but -q,
# --no-h5 and --csv; the coarse mesh for the order is the same default run
# with --mesh alone
./shell_cap -q --no-h5 --csv shell.csv
./shell_cap -q --no-h5 --mesh 9x24 --csv coarse.csv
./shell_cap --help > help.txt
grep -q "^default run: sweep r_p from 20 to 8 in 3 steps$" help.txt && \
  grep -q "^solver (the spec's): updates = 40$" help.txt && \
  grep -q "elements around x along (spec: 12x32)" help.txt \
  || { echo "FAIL: --help does not show the spec's default run"; cat help.txt; exit 1; }
./cap --quiet --no-h5 --tol 1e-8 --set x_pole=0.05 --sweep r_p=20:8:3 --csv axi.csv
/usr/bin/python3 - <<'PY'
import csv, math, sys
sh = list(csv.DictReader(open("shell.csv")))
co = list(csv.DictReader(open("coarse.csv")))
ax = [{k.split(" ")[0]: float(v) for k, v in r.items()} for r in csv.DictReader(open("axi.csv"))]
bad = 0
if len(sh) != 4 or len(co) != 4 or len(ax) != 4:
    print("FAIL: %d, %d and %d rows, want 4" % (len(sh), len(co), len(ax))); sys.exit(1)
p16 = ax[1]["p_collar"]
for s, a in zip(sh, ax):
    rp = float(s["r_p"])
    if abs(rp - a["r_p"]) > 1e-12:
        print("FAIL: r_p %s vs %s" % (s["r_p"], a["r_p"])); bad = 1
    line = "r_p %4.1f:" % rp
    for col, acol in (("p_collar", "p_collar"), ("E_bend", "E_bend"), ("height_nm", "height_nm")):
        x, y = float(s[col]), a[acol]
        if col == "p_collar" and rp == 20:
            err, kind = abs(x - y) / p16, "of p(16)"
        else:
            err, kind = abs(x / y - 1), "rel"
        line += " %s %.7g (axi %.7g, %s %.1e)" % (col, x, y, kind, err)
        if not err < 1e-3:
            print("FAIL %s at r_p = %g: %.3e" % (col, rp, err)); bad = 1
    print(line)
    er = abs(float(s["radius_nm"]) - rp) / rp
    ea = float(s["area_err"])
    print("   rim radius - r_p %.1e, area error %.1e, Newton its %s" % (er, ea, s["newton_its"]))
    if not (er < 1e-9 and ea < 1e-8):
        print("FAIL condition or area at r_p = %g" % rp); bad = 1
for s, c, a in list(zip(sh, co, ax))[1:]:
    line = "order 9x24 -> 12x32 at r_p %4.1f:" % float(s["r_p"])
    for col in ("p_collar", "E_bend"):
        y = a[col]
        e1, e2 = abs(float(c[col]) - y), abs(float(s[col]) - y)
        order = math.log(e1 / e2) / math.log(4.0 / 3.0)
        line += " %s %.2f (%.1e -> %.1e)" % (col, order, e1 / abs(y), e2 / abs(y))
        if not 3.3 <= order <= 5.5:
            print("FAIL order of %s at r_p = %s: %.2f" % (col, s["r_p"], order)); bad = 1
    print(line)
sys.exit(bad)
PY
