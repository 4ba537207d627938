#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Installs granflow's Debian build and run dependencies when any is missing (needs root or sudo).
set -euo pipefail
pkgs=(build-essential cmake ninja-build pkg-config
      libtrilinos-kokkos-dev libtrilinos-kokkos-kernels-dev
      libhdf5-dev libyaml-cpp-dev libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
      libgtest-dev libbenchmark-dev libmetis-dev libopenmpi-dev openmpi-bin
      python3 python3-numpy python3-matplotlib python3-h5py python3-yaml
      gmsh       # meshes the .geo of cases/conical_hopper.yaml at run time
      chromium)  # renders report.html in the report test (tests/report/test_report.py)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all Debian packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
