#!/usr/bin/env bash
# install.export: `cmake --install` into a fresh prefix, then a hand-written
# problem (tests/cli/linprob.c) is built out of tree against the installed
# copy only, once with find_package(memrt) (memrt::memrt) and once with
# pkg-config, and each program must solve it: slope = k / sin k, k = sqrt(p),
# at p = 1: 1.188395106 (the closed form of linprob.c).  The installed
# memc and memplot must run too, and the installed memc must build a shell
# program (libmemshell, memshell.h from the prefix) whose tube has the
# rest radius sqrt(kappa/(4 sigma)) = 7.0710678 nm to 1e-4; the same problem
# emitted as C (--emit-c) with a main of one's own (shell_main.c) must build
# against the installed libmemshell with find_package(memshell) and with
# pkg-config, and give the same radius.  The installed memc must build an
# axisymmetric program too (tests/emit/small.mem: L = pi/2 to 1e-8 with
# either linear solver).  With the 4th argument ON (the build linked
# SUNDIALS, KLU, libsz and zlib from their static archives,
# MEMC_STATIC_DEPS) the libmemrt programs, however built, must need no
# shared library but libc, libm and the dynamic loader.
set -euo pipefail
build=$1 src=$2 work=$3 static=${4:-OFF}
rm -rf "$work"
mkdir -p "$work"
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >/dev/null
for f in lib/libmemrt.a include/memrt.h include/memrt_abi.h lib/cmake/memrt/memrtConfig.cmake \
         lib/cmake/memrt/memrtConfigVersion.cmake lib/cmake/memrt/memrtTargets.cmake \
         lib/pkgconfig/memrt.pc bin/memc bin/memplot lib/libmemshell.a include/memshell.h \
         include/memshell_abi.h lib/cmake/memshell/memshellConfig.cmake \
         lib/cmake/memshell/memshellConfigVersion.cmake lib/cmake/memshell/memshellTargets.cmake \
         lib/pkgconfig/memshell.pc; do
  [ -e "$prefix/$f" ] || { echo "install.export: $prefix/$f not installed" >&2; exit 1; }
done

check() {  # program label
  out=$("$1" --no-sweep --quiet --no-h5 --csv -)
  slope=$(printf '%s\n' "$out" | sed -n 2p | cut -d, -f2)
  awk -v s="$slope" 'BEGIN { d = s - 1.188395106; if (d < 0) d = -d; exit !(d < 1e-6) }' ||
    { echo "install.export: $2: slope $slope, expected 1.188395106" >&2; printf '%s\n' "$out" >&2; exit 1; }
  echo "install.export: $2: slope $slope"
}

# 1. CMake package, in a project that knows nothing of memc's tree
cmake -S "$src/tests/install/consumer" -B "$work/consumer" \
  -DCMAKE_PREFIX_PATH="$prefix" -DLINPROB="$src/tests/cli/linprob.c" >"$work/configure.log"
grep "memrt 0.1.0 (ABI" "$work/configure.log"
cmake --build "$work/consumer" >"$work/build.log"
check "$work/consumer/linprob" "find_package(memrt)"

# 2. pkg-config, one compiler line
export PKG_CONFIG_PATH=$prefix/lib/pkgconfig
pkg-config --exists memrt
cc -std=c11 "$src/tests/cli/linprob.c" $(pkg-config --cflags --libs memrt) -o "$work/linprob_pc"
check "$work/linprob_pc" "pkg-config"
[ "$(pkg-config --modversion memrt)" = 0.1.0 ]

# 3. the installed tools
"$prefix/bin/memplot" --help >/dev/null
# an axisymmetric program from the installed memc: L = pi/k, k = 2
"$prefix/bin/memc" "$src/tests/emit/small.mem" -o "$work/small"
for ls in klu banded; do
  L=$("$work/small" --quiet --no-h5 --linear-solver $ls --csv - | sed -n 2p | cut -d, -f2)
  awk -v l="$L" 'BEGIN { d = l / 1.5707963267948966 - 1; if (d < 0) d = -d; exit !(d < 1e-8) }' ||
    { echo "install.export: small ($ls): L $L, expected pi/2" >&2; exit 1; }
  echo "install.export: small from the installed memc ($ls): L $L"
done
# static SUNDIALS/KLU/szip/zlib: only glibc is loaded at run time
if [ "$static" = ON ]; then
  for p in "$work/consumer/linprob" "$work/linprob_pc" "$work/small"; do
    extra=$(readelf -d "$p" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' |
            grep -v -x -E 'libc\.so\.6|libm\.so\.6|ld-linux-x86-64\.so\.2' || true)
    [ -z "$extra" ] ||
      { echo "install.export: $p needs shared $extra (MEMC_STATIC_DEPS)" >&2; exit 1; }
  done
  echo "install.export: libmemrt programs need only libc and libm"
fi
# a shell program from the installed memc (its libmemshell, not the build's)
"$prefix/bin/memc" "$src/tests/shell/cylinder.mem" -o "$work/cylinder"
export OMPI_MCA_plm=isolated OMPI_MCA_btl=self,vader OMPI_ALLOW_RUN_AS_ROOT=1 \
  OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
r=$("$work/cylinder" -q --no-h5 --degree 3 --mesh 16x3 --csv - | sed -n 2p | cut -d, -f7)
awk -v r="$r" 'BEGIN { d = r / 7.0710678118654755 - 1; if (d < 0) d = -d; exit !(d < 1e-4) }' ||
  { echo "install.export: shell program: radius $r, expected 7.0711" >&2; exit 1; }
echo "install.export: shell program from the installed memc: radius $r"

# 4. a shell program of one's own: the installed memc's C (--emit-c) and a
# main (shell_main.c), built with find_package(memshell) and with pkg-config
shell_radius() {  # program label
  r=$("$1" -q --no-h5 --degree 3 --mesh 16x3 --csv - | sed -n 2p | cut -d, -f7)
  awk -v r="$r" 'BEGIN { d = r / 7.0710678118654755 - 1; if (d < 0) d = -d; exit !(d < 1e-4) }' ||
    { echo "install.export: $2: radius $r, expected 7.0711" >&2; exit 1; }
  echo "install.export: $2: radius $r"
}
"$prefix/bin/memc" "$src/tests/shell/cylinder.mem" --emit-c "$work/cylinder.c"
cmake -S "$src/tests/install/shell_consumer" -B "$work/shell_consumer" \
  -DCMAKE_PREFIX_PATH="$prefix" -DPROBLEM="$work/cylinder.c" \
  -DSHELL_MAIN="$src/tests/install/shell_main.c" >"$work/shell_configure.log"
grep "memshell 0.1.0 (shell ABI" "$work/shell_configure.log"
cmake --build "$work/shell_consumer" >"$work/shell_build.log"
shell_radius "$work/shell_consumer/cylinder" "find_package(memshell)"
pkg-config --exists memshell
cc -std=c11 "$work/cylinder.c" "$src/tests/install/shell_main.c" \
  $(pkg-config --cflags --libs memshell) -o "$work/cylinder_pc"
shell_radius "$work/cylinder_pc" "pkg-config memshell"
[ "$(pkg-config --modversion memshell)" = 0.1.0 ]
echo "install.export: ok"
