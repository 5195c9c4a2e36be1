#!/usr/bin/env bash
# run_pull_traction.sh MEMC SRCDIR WORKDIR -- the tether pull under force
# control by an edge traction (pull_traction.mem: the clamped 2 nm ring
# free along z, pulled by a dead traction of total F) against the
# axisymmetric twin pull_axi.mem (the ring clamped at the height z):
#   * F = 0 ... 12 pN in 1 pN steps (degree 3, 10 x 10, each step at
#     mu = 1 relaxed to 0.1, 10 reference updates a solve, a fixed count:
#     the settings of the shipped specs/shell/pull.mem, docs/shell.md "The
#     tether pull");
#   * the twin's force at the shell's ring height h_ring, F_twin(h),
#     against F: 2e-4 relative at every F = 1 ... 12 pN (the
#     displacement-controlled default run's bound; measured 2026-12-20
#     7.5e-5 to 9.8e-5; degree 2 on 12 x 12 gave 1.8e-3 at 2 pN);
#   * the ring stays level (mean nx^2 + ny^2 < 1e-12) and h_ring grows
#     with F;
#   * the level-ring penalty does not change the solution: F = 0 ... 3 pN
#     at mu = 1 with gam = 0 and gam = 10^4 give the same h_ring to 2e-6
#     nm (measured 7.7e-7 nm at 3 pN on degree 3, 10 x 10, 1e-9 on degree
#     2: the ten fixed updates stop short of the outer loop's fixed point,
#     and the penalty's rows change the Newton path; without the penalty the
#     ring's tilt grows with the reference updates and Newton fails near
#     6 pN, docs/shell.md).
set -euo pipefail
memc=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$memc" "$src/pull_traction.mem" -o pull_traction
"$memc" "$src/pull_axi.mem" -o pull_axi
./pull_traction -q --no-h5 --updates 10 --updates-fixed --relax mu=0.1 \
  --sweep F=0:12:12 --csv shell.csv
./pull_traction -q --no-h5 --updates 10 --updates-fixed --sweep F=0:3:3 \
  --set gam=0 --csv free.csv
./pull_traction -q --no-h5 --updates 10 --updates-fixed --sweep F=0:3:3 \
  --csv level.csv
/usr/bin/python3 - <<'PY'
import csv, math, subprocess, sys
bad = []
for a, b in zip(csv.DictReader(open("free.csv")), csv.DictReader(open("level.csv"))):
    d = abs(float(a["h_ring"]) - float(b["h_ring"]))
    print("F %s pN, mu = 1: h_ring %s (gam = 0) vs %s (gam = 1e4), diff %.1e" % (a["F"], a["h_ring"], b["h_ring"], d))
    if not d < 2e-6: bad.append("the penalty changed h_ring at F=%s by %g" % (a["F"], d))
rows = list(csv.DictReader(open("shell.csv")))
if len(rows) != 13: bad.append("%d rows, want 13" % len(rows))
last = -1.0
for r in rows:
    F, h, tilt = float(r["F"]), float(r["h_ring"]), float(r["tilt"])
    if not h > last - 1e-12: bad.append("h_ring %g at F=%g not above %g" % (h, F, last))
    last = h
    if abs(tilt) > 1e-12: bad.append("ring tilt %g at F=%g" % (tilt, F))
    if F == 0: continue
    n = max(1, math.ceil(h))
    subprocess.run(["./pull_axi", "-q", "--no-h5", "--sweep", "z=0:%.12g:%d" % (h, n),
                    "--csv", "axi.csv"], check=True)
    a = list(csv.DictReader(open("axi.csv")))[-1]
    if abs(float(a["z [nm]"]) - h) > 1e-9: bad.append("twin at z=%s, want %g" % (a["z [nm]"], h))
    fa = float(a["F_pN [pN]"])
    err = abs(fa / F - 1)
    print("F %4.1f pN: h_ring %.6f nm, twin's force there %.6f pN, rel %.2e" % (F, h, fa, err))
    tol = 2e-4
    if not err < tol:
        bad.append("force at F=%g (h=%g): twin %g, rel %.2e > %g" % (F, h, fa, err, tol))
for b in bad: print("FAIL", b)
sys.exit(1 if bad else 0)
PY
echo "run_pull_traction: all checks passed"
