#!/usr/bin/env bash
# run_cli.sh MEMC SPEC WORKDIR -- `memc -o` on a shell spec, then the
# program's command line: a sweep in sigma at kappa = 40 (radius and axial
# force against sqrt(kappa/(4 sigma)) and 2 pi sqrt(sigma kappa) to 2e-5,
# degree 3, 32 x 3), the VTK collection of the sweep, and the errors of a
# bad option and a bad parameter name (exit 2, the valid choices listed),
# the human table on stdout without --csv.
set -euo pipefail
memc=$1 spec=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$memc" "$spec" -o cylinder
./cylinder -q --degree 3 --mesh 32x3 --set kappa=40 \
  --sweep sigma=0.05:0.2:3 --csv sweep.csv --vtk "$work/sweep"
/usr/bin/python3 - <<'PY'
import csv, math, sys
import xml.etree.ElementTree as ET
rows = list(csv.DictReader(open("sweep.csv")))
bad = 0
if len(rows) != 4:
    print("FAIL: %d rows, want 4" % len(rows)); sys.exit(1)
for r in rows:
    k, s = float(r["kappa"]), float(r["sigma"])
    er = abs(float(r["radius_mean_nm"]) / math.sqrt(k / (4 * s)) - 1)
    ef = abs(float(r["F_axial_pN"]) / (2 * math.pi * math.sqrt(s * k)) - 1)
    print("sigma %.3f: radius err %.2e, force err %.2e" % (s, er, ef))
    if not (k == 40 and er < 2e-5 and ef < 2e-5):
        print("FAIL at sigma %g" % s); bad = 1
files = [d.get("file") for d in ET.parse("sweep.pvd").getroot().iter("DataSet")]
if files != ["sweep_%d.vts" % i for i in range(4)]:
    print("FAIL: pvd lists %s" % files); bad = 1
for f in files:
    ET.parse(f)  # well-formed
sys.exit(bad)
PY
set +e
./cylinder --bogus > out.txt 2>&1; rc=$?
set -e
[ $rc -eq 2 ] && grep -q "unknown option '--bogus' (valid: --set, --sweep" out.txt \
  || { echo "FAIL: --bogus gave $rc"; cat out.txt; exit 1; }
set +e
./cylinder --set kapa=1 > out.txt 2>&1; rc=$?
set -e
[ $rc -eq 2 ] && grep -q "no parameter 'kapa'; the parameters: kappa sigma" out.txt \
  || { echo "FAIL: --set kapa gave $rc"; cat out.txt; exit 1; }
# an outer loop that has not converged within its budget is a failure,
# not a silently reported state: 2 reference updates for the relaxation
# from 9 nm (it needs about 7): exit 1, the message names the step, the
# gap reached and the tolerance; --updates-fixed accepts the same state
set +e
./cylinder -q --degree 3 --mesh 16x3 --updates 2 --no-h5 --csv budget.csv > out.txt 2>&1; rc=$?
set -e
[ $rc -eq 1 ] && grep -qE "error: step 0: the outer loop did not converge in 2 reference updates: max \|x - X\| = [0-9.e+-]+ \(tolerance 1\.000e-08\); raise --updates" out.txt \
  && [ "$(wc -l < budget.csv)" -eq 1 ] \
  || { echo "FAIL: a 2-update budget gave $rc"; cat out.txt; exit 1; }
./cylinder -q --degree 3 --mesh 16x3 --updates 2 --updates-fixed --no-h5 --csv fixed.csv
[ "$(wc -l < fixed.csv)" -eq 2 ] || { echo "FAIL: --updates-fixed gave no row"; exit 1; }
# the outer loop's cost (docs/shell.md, "The outer loop"): the relaxation
# from 9 nm converges in <= 10 solves (Anderson mixing; plain updates,
# falling by 1/3 each, need about 17) with <= 5 factorizations (kept
# across the solves; one an iteration would be about 25); measured 8, 3
./cylinder --degree 3 --mesh 16x3 --no-h5 --csv cost.csv > /dev/null 2> cost.err
# without --csv, stdout is the human table (the axisymmetric programs'
# layout): a header "step value radius_mean_nm ...", then the row, whose
# columns are cost.csv's to the table's 6 digits
./cylinder --degree 3 --mesh 16x3 --no-h5 > table.txt 2> /dev/null
/usr/bin/python3 - <<'PY2'
import csv, sys
head, *rows = [l.split() for l in open("table.txt")]
c = next(csv.DictReader(open("cost.csv")))
bad = head[:3] != ["step", "value", "radius_mean_nm"] or len(rows) != 1 \
    or rows[0][:2] != ["0", "-"]
for name, val in zip(head[2:], rows[0][2:] if rows else []):
    x = float(c[name])
    bad |= abs(float(val) - x) > 1e-5 * max(abs(x), 1e-300)
if bad:
    print("FAIL: the table on stdout:", open("table.txt").read()); sys.exit(1)
print("table: %d columns, row 0 equals the CSV to 6 digits" % len(head))
PY2
line=$(grep "memshell: converged:" cost.err)
# --update-diag: a diag line per reference update, after its solve line
# (none without it)
./cylinder --degree 3 --mesh 16x3 --no-h5 --update-diag --csv diag.csv > /dev/null 2> diag.err
nd=$(grep -c "^memshell: diag [0-9]*: normal max .* tangential max .* E .* dE " diag.err || true)
ns=$(grep -c "^memshell: solve [0-9]*:" diag.err || true)
[ "$nd" -ge 1 ] && [ "$nd" -eq "$ns" ] && ! grep -q "memshell: diag" cost.err \
  || { echo "FAIL: --update-diag: $nd diag lines for $ns solves"; exit 1; }
solves=$(sed -E 's/.*converged: ([0-9]+) solves.*/\1/' <<< "$line")
facs=$(sed -E 's/.* ([0-9]+) factorizations.*/\1/' <<< "$line")
[ "$solves" -le 10 ] && [ "$facs" -le 5 ] \
  || { echo "FAIL: outer loop cost: $line"; exit 1; }
echo "outer loop: $line"
# the spec's default run (`sweep NAME from A to B steps N`): the same
# spec with a sweep in sigma appended runs it without --sweep (3 rows at
# sigma 0.1, 0.15, 0.2, radius against sqrt(kappa/(4 sigma)) to 1e-3 at
# 16 x 3, degree 3: the mesh's error is 1.8e-5); --help names it;
# --no-sweep solves once; --sweep with --no-sweep is a usage error
{ cat "$spec"; echo "sweep sigma from 0.1 to 0.2 steps 2"; } > swept.mem
"$memc" swept.mem -o swept
./swept --help | grep -q "^default run: sweep sigma from 0.1 to 0.2 in 2 steps$" \
  || { echo "FAIL: --help lacks the default run"; exit 1; }
./cylinder --help | grep -q "^default run: one solve at the parameters' values$" \
  || { echo "FAIL: cylinder's --help lacks its default run"; exit 1; }
./swept -q --degree 3 --mesh 16x3 --no-h5 --csv default.csv
/usr/bin/python3 - <<'PY'
import csv, math, sys
rows = list(csv.DictReader(open("default.csv")))
sig = [float(r["sigma"]) for r in rows]
if [round(s, 12) for s in sig] != [0.1, 0.15, 0.2]:
    print("FAIL: default run's sigma values %s" % sig); sys.exit(1)
for r in rows:
    k, s = float(r["kappa"]), float(r["sigma"])
    er = abs(float(r["radius_mean_nm"]) / math.sqrt(k / (4 * s)) - 1)
    print("default run sigma %.3f: radius err %.2e" % (s, er))
    if er > 1e-3:
        print("FAIL"); sys.exit(1)
PY
./swept -q --degree 3 --mesh 16x3 --no-h5 --no-sweep --csv once.csv
[ "$(wc -l < once.csv)" -eq 2 ] || { echo "FAIL: --no-sweep gave $(wc -l < once.csv) lines"; exit 1; }
set +e
./swept --no-sweep --sweep sigma=0.1:0.2:2 > out.txt 2>&1; rc=$?
set -e
[ $rc -eq 2 ] && grep -q "give --sweep or --no-sweep, not both" out.txt \
  || { echo "FAIL: --sweep with --no-sweep gave $rc"; cat out.txt; exit 1; }
echo "run_cli: all checks passed"
