#!/usr/bin/env bash
# Installs what wearstep needs from Debian's packages (when missing) and builds it into build/.
# Usage: bash tools/setup.sh [extra cmake arguments]
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake libeigen3-dev libhdf5-dev libboost-program-options-dev
          libcgal-dev libgmp-dev libmpfr-dev zlib1g-dev catch2 hdf5-tools
          python3-h5py python3-matplotlib python3-numpy snakemake
          python3-meshio paraview python3-paraview libsleef-dev)
# The export tests' readers: meshio, ParaView's pvpython and VTK's Python module. Debian 12's
# python3-paraview ships both pvpython and the `vtk` module (VTK 9.2) and conflicts with
# python3-vtk9, so it stands for both; installing python3-vtk9 would remove pvpython.
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "installing: ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build build -j "$(nproc 2>/dev/null || echo 2)"
echo "built: build/wearstep (try: build/wearstep --help)"
