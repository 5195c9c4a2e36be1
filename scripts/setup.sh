#!/usr/bin/env bash
# Set up a fresh Debian 12 machine for memc: install the Debian packages the
# build and tests need (idempotent), then build memc and the runtime and
# install them (memc on PATH).  Run as root.
set -euo pipefail
cd "$(dirname "$0")/.."

pkgs=(build-essential cmake pkg-config flex bison
      libsundials-dev libsuitesparse-dev libgsl-dev libhdf5-dev
      valgrind python3
      python3-h5py python3-numpy python3-matplotlib  # memplot (tools/memplot)
      python3-vtk9 xvfb xauth libgl1-mesa-dri  # tests/plot: VTK read-back, offscreen render (Xvfb GLX, Mesa software)
      vim  # tests/plot: editors/vim syntax groups checked in vim itself
      clang libclang-rt-dev  # clang + libFuzzer: tests/fuzz/run.sh
      libpetsc-real-dev libopenmpi-dev) # libmemshell (shell/): PETSc 3.18 with MUMPS, MPI
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# A user's build never turns warnings into errors; scripts/test.sh (CI)
# sets MEMC_WERROR=ON.
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DMEMC_WERROR="${MEMC_WERROR:-OFF}" >/dev/null
cmake --build build -j"$(nproc)"
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
$SUDO cmake --install build >/dev/null
echo "setup: memc installed as $(command -v memc || echo /usr/local/bin/memc)" >&2
