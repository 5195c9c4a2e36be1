#!/usr/bin/env bash
# run_revolve.sh MEMC SRCDIR WORKDIR TESTBIN -- writes tube.h5 (specs/tube.mem
# built by this memc, --sweep r_p=20:16:1: step 0 the rest cylinder, step
# 1 r_p = 16 nm), a file that is not HDF5 and one without a state x
# (tests/emit/minimal.mem's) into WORKDIR, then runs
# revolve_test there (its specs read "tube.h5" from the working directory).
set -euo pipefail
memc=$1 src=$2 work=$3 bin=$4
rm -rf "$work" && mkdir -p "$work" && cd "$work"
"$memc" "$src/specs/tube.mem" -o tube
./tube --quiet --tol 1e-8 --sweep r_p=20:16:1 --h5 tube.h5 --csv axi.csv
echo "not an HDF5 file" > not_hdf5.h5
"$memc" "$src/tests/emit/minimal.mem" -o minimal   # one state, named y
./minimal --quiet --h5 noxy.h5
exec "$bin"
