#!/usr/bin/env bash
# run_helix.sh MEMC SRCDIR WORKDIR -- a helical pressure band written as
# one line of a shell spec (tests/shell/helix.mem: band = step(cos(2 pi
# (u - Z/pitch)), cos(pi w), g), the issue's "a collar band and a
# helical band are both one line"), integrated by the program's outputs
# over the rest cylinder and checked against closed forms.  With s = u -
# Z/P and the band's profile b(s) = step(cos 2 pi s, cos pi w, g), on a
# cylinder of radius R and length L (outward normal (cos 2 pi u, sin 2 pi
# u, 0)):
#   band_area = 2 pi R L C0,             C0 = int_0^1 b(s) ds,
#   band_nx   = R C1 P sin(2 pi L/P),    C1 = int_0^1 b(s) cos(2 pi s) ds,
#   band_ny   = R C1 P (1 - cos(2 pi L/P)),
# C0 and C1 by the trapezoid rule on 2^16 points (spectrally exact for a
# smooth periodic b).  The moments depend on the pitch and the winding's
# sense, so a wrong u, Z, pitch or sign fails: a left-handed band (Z/P ->
# -Z/P) flips band_ny's sign.  Asserted to 1e-6 relative with R the
# program's mean radius (measured 2026-12-20: <= 7.5e-8 at two pitches and
# widths; the rest radius sqrt(kappa/(4 sigma)) is met to 4.5e-8).
set -euo pipefail
memc=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$memc" "$src/helix.mem" -o helix
./helix -q --no-h5 --csv a.csv
./helix -q --no-h5 --set pitch=40 --set w=0.1 --set g=8 --csv b.csv
/usr/bin/python3 - <<'PY'
import csv, math, sys
import numpy as np
bad = 0
for f in ("a.csv", "b.csv"):
    r = next(csv.DictReader(open(f)))
    R, L, P = float(r["radius_mean_nm"]), float(r["L"]), float(r["pitch"])
    w, g = float(r["w"]), float(r["g"])
    s = np.arange(1 << 16) / float(1 << 16)
    b = 0.5 * (1 + np.tanh(g * (np.cos(2 * np.pi * s) - math.cos(math.pi * w))))
    C0, C1 = b.mean(), (b * np.cos(2 * np.pi * s)).mean()
    want = {"band_area": 2 * math.pi * R * L * C0,
            "band_nx": R * C1 * P * math.sin(2 * math.pi * L / P),
            "band_ny": R * C1 * P * (1 - math.cos(2 * math.pi * L / P)),
            "area": 2 * math.pi * R * L}
    line = "%s pitch %g w %g:" % (f, P, w)
    for k, v in want.items():
        x = float(r[k]); e = abs(x / v - 1)
        line += " %s %.8g (%.1e)" % (k, x, e)
        if not e < 1e-6:
            print("FAIL %s in %s: %.10g, closed form %.10g" % (k, f, x, v)); bad = 1
    rr = abs(R / math.sqrt(float(r["kappa"]) / (4 * float(r["sigma"]))) - 1)
    line += " | radius %.1e" % rr
    if not rr < 1e-6:
        print("FAIL rest radius in %s: %.1e" % (f, rr)); bad = 1
    print(line)
sys.exit(bad)
PY
