#!/bin/sh
# stage_bar.sh MEMC SPEC WORKDIR -- the progress bar of a run with two
# preparation stages (stages2.mem), on a terminal (script(1) gives the
# program one): each stage's lines name that stage and its own parameter,
# with the values that stage sweeps.
memc=$1 spec=$2 dir=$3
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir" || exit 1
"$memc" "$spec" -o stages2 || exit 1
script -qec "./stages2 --no-h5" /dev/null | tr '\r' '\n' > bar.txt || exit 1
bad=0
for want in "stage 'relax': 1/5 k = 0.5 " "stage 'relax': 5/5 k = 2 " \
            "stage 'load': 1/6 A = 0 " "stage 'load': 6/6 A = 0.3 "; do
  grep -qF -- "$want" bar.txt || { echo "FAIL: no line '$want'"; bad=1; }
done
# the first stage's lines never carry the second's name, and back
grep -a "stage 'relax'" bar.txt | grep -q " A = " && { echo "FAIL: relax shows A"; bad=1; }
grep -a "stage 'load'" bar.txt | grep -q " k = " && { echo "FAIL: load shows k"; bad=1; }
[ $bad = 0 ] || { echo "---- bar:"; sort -u bar.txt | head -30; }
exit $bad
