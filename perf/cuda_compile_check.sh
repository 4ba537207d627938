#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# CUDA compile check (not in CI: a full build takes ~20 min on 2 cores). Builds Kokkos and Kokkos
# Kernels 4.6.01 from source through the same FetchContent path as the `openmp` preset
# (cmake/BundledKokkos.cmake), with Kokkos_ENABLE_CUDA=ON and Kokkos_ARCH_<ARCH>=ON, and granflow
# with Kokkos' nvcc_wrapper as its C++ compiler, in build/cuda.
#
#   perf/cuda_compile_check.sh                 # configure, then build TARGETS (default: all)
#   TARGETS="kokkoscore granflow_kernels" perf/cuda_compile_check.sh
#   ARCH=AMPERE80 SM=sm_80 perf/cuda_compile_check.sh
#   CONFIGURE_ONLY=1 perf/cuda_compile_check.sh
#
# Where a GPU is visible (nvidia-smi -L lists one) and everything was built, it then runs the
# unit and physics tests and the tiny benchmarks on it (ctest -L 'unit|physics|perf').
# Environment: ARCH (Kokkos_ARCH_ suffix, default HOPPER90), SM (nvcc's -arch for the wrapper's
# own default, default sm_90), TARGETS, JOBS (default 2), CONFIGURE_ONLY, BUILD_DIR (default
# build/cuda), GRANFLOW_THIRD_PARTY_DIR (folder with the two archives; default
# ../shared/third_party when it has them, else they are downloaded from GitHub).
set -euo pipefail
cd "$(dirname "$0")/.."
ARCH=${ARCH:-HOPPER90}
SM=${SM:-sm_90}
JOBS=${JOBS:-2}
B=${BUILD_DIR:-build/cuda}
V=4.6.01
tp=${GRANFLOW_THIRD_PARTY_DIR:-}
if [ -z "$tp" ] && [ -f ../shared/third_party/kokkos-$V.tar.gz ]; then
  tp=$(cd ../shared/third_party && pwd)
fi
command -v nvcc >/dev/null || { echo "cuda_compile_check: nvcc not in PATH" >&2; exit 2; }
nvcc --version | tail -2

# nvcc_wrapper must be the C++ compiler before project() runs, i.e. before FetchContent unpacks
# Kokkos: take it from the same archive. Its built-in default -arch=sm_70 no longer exists in
# CUDA 13 and is what CMake's compiler checks use, so the copy's default becomes $SM.
mkdir -p "$B/_nvcc_wrapper"
w="$B/_nvcc_wrapper/nvcc_wrapper"
if [ ! -x "$w" ]; then
  if [ -n "$tp" ]; then
    archive="$tp/kokkos-$V.tar.gz"
  else
    archive="$B/_nvcc_wrapper/kokkos-$V.tar.gz"
    curl -fsSL -o "$archive" "https://github.com/kokkos/kokkos/archive/refs/tags/$V.tar.gz"
  fi
  tar -xzf "$archive" -O "kokkos-$V/bin/nvcc_wrapper" | sed "s/^default_arch=\"sm_70\"/default_arch=\"$SM\"/" > "$w"
  chmod +x "$w"
fi

tp_arg=()
[ -n "$tp" ] && tp_arg=(-DGRANFLOW_THIRD_PARTY_DIR="$tp")
t0=$SECONDS
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=Release "${tp_arg[@]}" \
      -DGRANFLOW_BUILD_KOKKOS=ON -DCMAKE_CXX_COMPILER="$PWD/$w" \
      -DKokkos_ENABLE_CUDA=ON -DKokkos_ENABLE_OPENMP=OFF -DKokkos_ARCH_"$ARCH"=ON
echo "cuda_compile_check: configure took $((SECONDS - t0)) s"
[ -n "${CONFIGURE_ONLY:-}" ] && exit 0

t0=$SECONDS
# shellcheck disable=SC2086
cmake --build "$B" -j "$JOBS" ${TARGETS:+--target $TARGETS}
echo "cuda_compile_check: build of ${TARGETS:-all} took $((SECONDS - t0)) s"

if [ -z "${TARGETS:-}" ] && command -v nvidia-smi >/dev/null && nvidia-smi -L >/dev/null 2>&1; then
  nvidia-smi -L
  ctest --test-dir "$B" -L 'unit|physics|perf' --output-on-failure
else
  echo "cuda_compile_check: no GPU visible (or a partial build): compiled only, nothing run"
fi
