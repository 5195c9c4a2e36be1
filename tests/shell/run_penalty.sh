#!/usr/bin/env bash
# run_penalty.sh MEMC SRCDIR WORKDIR -- the seed's penalty form of the
# rings' normal condition (cylinder_penalty.mem, gamma kappa nz^2) against
# the exact slope ties (cylinder.mem), same mesh (degree 3, 16 x 3): as
# gamma grows by 10, the radius's distance to the exact-condition result
# must fall by >= 30 (measured ~100: it is quadratic in the violation) and
# the radius spread (the local bending by the violated condition) by >= 7
# (measured ~10: linear); at gamma = 1e4 the two agree to 1e-8.
set -euo pipefail
memc=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$memc" "$src/cylinder.mem" -o cylinder
"$memc" "$src/cylinder_penalty.mem" -o cylinder_penalty
opts=(-q --degree 3 --mesh 16x3)
# the penalty form has a slow tangential drift mode (max |x - X| stalls
# near 2e-8 nm at gamma = 10, docs/shell.md): a fixed count of updates
popts=(--updates-fixed)
./cylinder "${opts[@]}" --csv exact.csv
for g in 10 100 1000 10000; do
  ./cylinder_penalty "${opts[@]}" "${popts[@]}" --set gamma=$g --csv "g$g.csv"
done
/usr/bin/python3 - <<'PY'
import csv, sys
row = lambda f: list(csv.DictReader(open(f)))[0]
ex = float(row("exact.csv")["radius_mean_nm"])
d, sp = [], []
for g in (10, 100, 1000, 10000):
    r = row("g%d.csv" % g)
    d.append(abs(float(r["radius_mean_nm"]) - ex) / ex)
    sp.append((float(r["radius_max_nm"]) - float(r["radius_min_nm"])) / ex)
    print("gamma %6d: |r - r_exact|/r %.3e, spread %.3e" % (g, d[-1], sp[-1]))
ex_sp = float(row("exact.csv")["radius_max_nm"]) - float(row("exact.csv")["radius_min_nm"])
print("exact slope ties: spread %.3e" % (ex_sp / ex))
bad = 0
for k in range(2):
    if not (d[k] / d[k + 1] >= 30 and (sp[k] - ex_sp / ex) / (sp[k + 1] - ex_sp / ex) >= 7):
        print("FAIL: gamma x10 from %d: distance / %.1f, spread / %.1f"
              % (10 ** (k + 1), d[k] / d[k + 1], (sp[k] - ex_sp / ex) / (sp[k + 1] - ex_sp / ex)))
        bad = 1
if not d[3] < 1e-8:
    print("FAIL: gamma 1e4: distance %.3e" % d[3]); bad = 1
print("run_penalty: %s" % ("all checks passed" if not bad else "FAILED"))
sys.exit(bad)
PY
