#!/usr/bin/env bash
# The memc files the plot tests read (ctest fixture plot_data):
#   tubule.h5    specs/tubule.mem, its default run (pull stage + 61 steps)
#   tubule_s.h5  the same with sigma = 0.25 pN/nm, r_p 20 -> 10 nm (overlay)
#   tube.h5      specs/tube.mem continued r_p 20 -> 1.9 nm: two folds,
#                branch segments 0, 1, 2, extrema and the end
#   single.h5    the tubule solved once (--no-sweep)
#   lin.h5       tests/cli/linprob.c (states y, z: not a membrane)
set -euo pipefail
memc=$1 specs=$2 out=$3 lin=$4
mkdir -p "$out"
cd "$out"
"$memc" "$specs/tubule.mem" -o tubule
"$memc" "$specs/tube.mem" -o tube
./tubule --quiet --h5 tubule.h5
./tubule --quiet --set sigma=0.25 --sweep r_p=20:10:20 --h5 tubule_s.h5
./tube --quiet --continue r_p=20:1.9 --h5 tube.h5
./tubule --quiet --no-sweep --h5 single.h5
"$lin" --quiet --h5 lin.h5
echo "plot data in $out"
