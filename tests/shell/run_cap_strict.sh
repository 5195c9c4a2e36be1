#!/usr/bin/env bash
# run_cap_strict.sh MEMC SRCDIR WORKDIR -- the 3D cap (specs/shell/cap.mem,
# its 12 x 32 mesh) constricted in 2 nm steps, r_p = 20, 18, ..., 8 nm
# (`--sweep r_p=20:8:6`, the spec's strict `solver updates = 40`, made
# explicit by --updates-strict): every step's outer loop must meet its
# tolerances within the 40 updates.  Before the joint mixing of the
# reference and the area multipliers (2026-12-20; docs/shell.md, "The
# outer loop's drift") the joint update had an unstable mode here: the
# 2 nm steps failed at 18 nm on 12 x 24 (Newton diverged after the area
# error grew by 3.3 an update) and the 4 nm steps at 12 nm on 16 x 32.
# Asserted: exit 0, 7 rows, each with the area error below the loop's
# 1e-9, and p_collar (18 ... 8 nm), E_bend and the hole's height (all
# seven) within 1e-3 relative of the axisymmetric twin (specs/cap.mem
# with x_pole = 0.05, rtol 1e-8; measured 2026-12-20: p_collar 1.7e-4 at
# 18 nm, <= 1.5e-4 from 16 to 10 nm, 5.6e-4 at 8 nm; E_bend <= 6.2e-5).
set -euo pipefail
memc=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$memc" "$src/specs/shell/cap.mem" -o shell_cap
"$memc" "$src/specs/cap.mem" -o cap
rc=0
./shell_cap --no-h5 --updates-strict --sweep r_p=20:8:6 --csv strict.csv 2> log.txt || rc=$?
grep "converged:\|failed" log.txt || true
[ $rc -eq 0 ] || { echo "FAIL: --updates-strict exit $rc"; tail -5 log.txt; exit 1; }
./cap --quiet --no-h5 --tol 1e-8 --set x_pole=0.05 --sweep r_p=20:8:6 --csv axi.csv
/usr/bin/python3 - <<'PY'
import csv, sys
sh = list(csv.DictReader(open("strict.csv")))
ax = [{k.split(" ")[0]: float(v) for k, v in r.items()} for r in csv.DictReader(open("axi.csv"))]
if len(sh) != 7 or len(ax) != 7:
    print("FAIL: %d and %d rows, want 7" % (len(sh), len(ax))); sys.exit(1)
bad = 0
for s, a in zip(sh, ax):
    rp = float(s["r_p"])
    if abs(rp - a["r_p"]) > 1e-12:
        print("FAIL: r_p %s vs %s" % (s["r_p"], a["r_p"])); bad = 1
    ea = float(s["area_err"])
    line = "r_p %4.1f: area error %.1e" % (rp, ea)
    if not ea < 1e-9:
        print("FAIL area error at r_p = %g: %.3e" % (rp, ea)); bad = 1
    for col in ("p_collar", "E_bend", "height_nm"):
        if col == "p_collar" and rp == 20:
            continue  # the small rest pressure: run_cap.sh checks it
        err = abs(float(s[col]) / a[col] - 1)
        line += ", %s %.1e" % (col, err)
        if not err < 1e-3:
            print("FAIL %s at r_p = %g: %.3e" % (col, rp, err)); bad = 1
    print(line)
sys.exit(bad)
PY
