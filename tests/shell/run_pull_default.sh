#!/usr/bin/env bash
# run_pull_default.sh MEMC SRCDIR WORKDIR -- the DEFAULT run of the
# shipped tether pull (specs/shell/pull.mem: `mesh degree 3 elements
# 10 x 10`, `sweep h from 0 to 10 steps 10` and `solver updates = 10
# fixed, relax mu = 0.1`), i.e. `./shell_pull` with no options but -q,
# --no-h5 and --csv, against its axisymmetric twin (pull_axi.mem, memc's
# collocation at rtol 1e-8, the same to 10 digits at 1e-12; seed
# Fig. S1).  Asserted:
#   * 11 rows h = 0, 1, ..., 10 nm, each reporting mu = 0.1 (the spec's
#     relaxation ran: the row is the state at the last value);
#   * the force -F_axial_inner_pN against the twin's F_pN within 2e-4
#     relative at EVERY h = 1 ... 10 nm (the issue's bound is 1e-3;
#     measured 9.8e-5 at 1 nm, 7.8e-5 ... 1.1e-4 at 2 ... 10 nm,
#     2026-12-20).  The 2e-4 fails the spec's former degree 2, 12 x 12
#     (2.0e-3 at 1 nm, 5.2e-4 to 5.9e-4 above), degree 3 on 8 x 8 (2.2e-4
#     at 1 nm ... 3.1e-4 at 10 nm) and the unrelaxed degree 3, 10 x 10
#     (mu = 1: 1.8e-4 at 1 nm, 2.1e-4 at 8 nm ... 2.7e-4 at 10 nm); the
#     issue's 1e-3 would catch only the first;
#   * the error is the mesh's: the same default run on 8 x 8 (--mesh
#     8x8 alone) has at every h a larger error of the same sign, falling
#     to 10 x 10 at an observed order log(e8/e10)/log(10/8) in [3, 6.5]
#     (measured 3.6 at 1 nm, where the mu = 0.1 bias of 2.2e-5 is left,
#     4.6 to 5.1 at 2 ... 10 nm; the a priori p + 1 = 4 of the circles);
#   * the default run equals the same sweep spelled out on the command
#     line (--mesh 10x10 --degree 3 --set mu=1 --updates 10
#     --updates-fixed --relax mu=0.1) to 1e-12 relative in every column:
#     the spec's settings are those options;
#   * the command line overrides them: --no-relax reports mu = 1 and is
#     farther from the twin than the relaxed default at h = 1 and 2 nm
#     (the stabilization's bias; --sweep h=0:2:2, measured 1.8e-4 and
#     1.1e-4 against the default's 9.8e-5 and 7.9e-5: asserted at least
#     3e-5 farther at 1 nm; on degree 2, 12 x 12 it was 5.0e-3),
#     --updates 2 keeps the spec's `fixed` (exit 0) and --updates-strict
#     drops it (the same run exits 1 naming the unconverged outer loop,
#     the converged step 0 kept), --help names the spec's solver settings.
set -euo pipefail
memc=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$memc" "$src/../../specs/shell/pull.mem" -o shell_pull
"$memc" "$src/pull_axi.mem" -o pull_axi
./pull_axi -q --no-h5 --sweep z=0:10:10 --csv axi.csv
./shell_pull -q --no-h5 --csv default.csv
./shell_pull -q --no-h5 --mesh 8x8 --csv coarse.csv
./shell_pull -q --no-h5 --mesh 10x10 --degree 3 --set mu=1 --updates 10 --updates-fixed \
  --relax mu=0.1 --sweep h=0:10:10 --csv explicit.csv
./shell_pull -q --no-h5 --no-relax --sweep h=0:2:2 --csv norelax.csv
./shell_pull -q --no-h5 --no-relax --updates 2 --sweep h=0:1:1 --csv upd2.csv
set +e
./shell_pull -q --no-h5 --no-relax --updates 2 --updates-strict --sweep h=0:1:1 \
  --csv strict.csv 2> strict.err
rc=$?
set -e
[ $rc -eq 1 ] && grep -q "error: step 1 of the sweep in h: the outer loop did not converge in 2 reference updates" strict.err \
  && [ "$(wc -l < strict.csv)" -eq 2 ] \
  || { echo "FAIL: --updates-strict gave exit $rc"; cat strict.err; exit 1; }
./shell_pull --help > help.txt
grep -q "^solver (the spec's): updates = 10 fixed, relax mu = 0.1$" help.txt \
  || { echo "FAIL: --help does not name the spec's solver settings"; cat help.txt; exit 1; }
grep -q "^default run: sweep h from 0 to 10 in 10 steps$" help.txt \
  || { echo "FAIL: --help does not name the default run"; exit 1; }
/usr/bin/python3 - <<'PY'
import csv, math, sys
bad = []
axi = {round(float(r["z [nm]"]), 9): float(r["F_pN [pN]"]) for r in csv.DictReader(open("axi.csv"))}
d = list(csv.DictReader(open("default.csv")))
e = list(csv.DictReader(open("explicit.csv")))
if [round(float(r["h"]), 9) for r in d] != [float(k) for k in range(11)]:
    bad.append("rows h = %s" % [r["h"] for r in d])
for r in d:
    if float(r["mu"]) != 0.1: bad.append("h %s: mu %s, want 0.1" % (r["h"], r["mu"]))
derr = {}
for r in d:
    h = round(float(r["h"]), 9)
    if h == 0: continue
    fs, fa = -float(r["F_axial_inner_pN"]), axi[h]
    err = derr[h] = abs(fs / fa - 1)
    print("h %4.1f: default run %.6f pN, twin %.6f pN, rel %.2e (tol 2e-4)" % (h, fs, fa, err))
    if not err < 2e-4: bad.append("force at h=%g: %g vs %g, rel %.2e" % (h, fs, fa, err))
c = list(csv.DictReader(open("coarse.csv")))
if len(c) != len(d): bad.append("%d rows on 8 x 8, %d on 10 x 10" % (len(c), len(d)))
for a, b in zip(c, d):
    h = round(float(b["h"]), 9)
    if h == 0: continue
    e8 = -float(a["F_axial_inner_pN"]) / axi[h] - 1
    e10 = -float(b["F_axial_inner_pN"]) / axi[h] - 1
    p = math.log(e8 / e10) / math.log(10 / 8) if e8 * e10 > 0 and e8 != e10 else float("nan")
    print("h %4.1f: 8 x 8 %.2e, 10 x 10 %.2e, order %.2f" % (h, e8, e10, p))
    if not 3 <= p <= 6.5: bad.append("order %g at h=%g (errors %.2e, %.2e)" % (p, h, e8, e10))
if len(e) != len(d): bad.append("%d explicit rows, %d default" % (len(e), len(d)))
for a, b in zip(d, e):
    for k in a:
        x, y = float(a[k]), float(b[k])
        if abs(x - y) > 1e-12 * max(1, abs(y)): bad.append("default vs explicit %s at h %s: %r vs %r" % (k, a["h"], x, y))
print("default run = the spelled-out command line in all %d columns of %d rows" % (len(d[0]), len(d)))
n = list(csv.DictReader(open("norelax.csv")))
if [round(float(r["h"]), 9) for r in n] != [0.0, 1.0, 2.0] or any(float(r["mu"]) != 1 for r in n):
    bad.append("--no-relax rows %s" % [(r["h"], r["mu"]) for r in n])
else:
    for r in n[1:]:
        h = round(float(r["h"]), 9)
        err = abs(-float(r["F_axial_inner_pN"]) / axi[h] - 1)
        print("--no-relax at h %g: rel %.2e, the default %.2e (mu = 1, the stabilization's bias)" % (h, err, derr[h]))
        if not err > derr[h] + (3e-5 if h == 1 else 0):
            bad.append("--no-relax at h=%g is not the unrelaxed solve: %.2e vs %.2e" % (h, err, derr[h]))
if len(list(csv.DictReader(open("upd2.csv")))) != 2: bad.append("--updates 2 rows")
for b in bad: print("FAIL", b)
sys.exit(1 if bad else 0)
PY
echo "run_pull_default: all checks passed"
