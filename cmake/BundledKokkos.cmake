# SPDX-License-Identifier: BSD-3-Clause
# Builds Kokkos and Kokkos Kernels 4.6.01 from source with the project (FetchContent) and exposes
# them as granflow::kokkos / granflow::kokkoskernels, the targets the rest of the build links.
# Used only with -DGRANFLOW_BUILD_KOKKOS=ON (presets `openmp`, `cuda`); the default build finds
# an installed Kokkos through GranflowKokkos.cmake instead.
#
# Source of the two release archives, in this order:
#   1. GRANFLOW_THIRD_PARTY_DIR (a folder holding kokkos-4.6.01.tar.gz and
#      kokkos-kernels-4.6.01.tar.gz): each file is checked against GRANFLOW_KOKKOS_SHA256 /
#      GRANFLOW_KOKKOSKERNELS_SHA256 before it is unpacked. It defaults to
#      ${CMAKE_SOURCE_DIR}/../shared/third_party when both archives are there (CI clones the
#      repository next to shared/), and to empty otherwise.
#   2. Empty GRANFLOW_THIRD_PARTY_DIR: the upstream tag archives by URL (GRANFLOW_KOKKOS_URL,
#      GRANFLOW_KOKKOSKERNELS_URL), checked against GRANFLOW_KOKKOS_URL_SHA256 /
#      GRANFLOW_KOKKOSKERNELS_URL_SHA256 when those are set (GitHub's generated archives are not
#      byte-identical to the local ones, so their hash differs).
# FETCHCONTENT_SOURCE_DIR_KOKKOS / FETCHCONTENT_SOURCE_DIR_KOKKOSKERNELS (standard FetchContent
# variables) point at already unpacked trees instead.
#
# Options are the ones the project needs and nothing else; each is a cache default, so a
# preset or -D may change it (the `cuda` preset turns Kokkos_ENABLE_CUDA on).

include(FetchContent)

set(GRANFLOW_KOKKOS_FETCH_VERSION "4.6.01")

set(_gf_tp_default "")
get_filename_component(_gf_tp_guess "${CMAKE_SOURCE_DIR}/../shared/third_party" ABSOLUTE)
if(EXISTS "${_gf_tp_guess}/kokkos-${GRANFLOW_KOKKOS_FETCH_VERSION}.tar.gz"
   AND EXISTS "${_gf_tp_guess}/kokkos-kernels-${GRANFLOW_KOKKOS_FETCH_VERSION}.tar.gz")
  set(_gf_tp_default "${_gf_tp_guess}")
endif()
set(GRANFLOW_THIRD_PARTY_DIR "${_gf_tp_default}" CACHE PATH
    "Folder with kokkos-${GRANFLOW_KOKKOS_FETCH_VERSION}.tar.gz and kokkos-kernels-${GRANFLOW_KOKKOS_FETCH_VERSION}.tar.gz (empty: download from GitHub)")

# SHA-256 of the local archives (the ones in shared/third_party, see its SHA256SUMS).
set(GRANFLOW_KOKKOS_SHA256 "b9d70e4653b87a06dbb48d63291bf248058c7c7db4bd91979676ad5609bb1a3a"
    CACHE STRING "SHA-256 of the local Kokkos archive")
set(GRANFLOW_KOKKOSKERNELS_SHA256 "95b9357f37ab3b9c3913c00741acb2501831c28ea8664de67818ae79c69c5908"
    CACHE STRING "SHA-256 of the local Kokkos Kernels archive")
set(GRANFLOW_KOKKOS_URL
    "https://github.com/kokkos/kokkos/archive/refs/tags/${GRANFLOW_KOKKOS_FETCH_VERSION}.tar.gz"
    CACHE STRING "Kokkos source archive downloaded when GRANFLOW_THIRD_PARTY_DIR is empty")
set(GRANFLOW_KOKKOSKERNELS_URL
    "https://github.com/kokkos/kokkos-kernels/archive/refs/tags/${GRANFLOW_KOKKOS_FETCH_VERSION}.tar.gz"
    CACHE STRING "Kokkos Kernels source archive downloaded when GRANFLOW_THIRD_PARTY_DIR is empty")
set(GRANFLOW_KOKKOS_URL_SHA256 "" CACHE STRING "SHA-256 of GRANFLOW_KOKKOS_URL (empty: not checked)")
set(GRANFLOW_KOKKOSKERNELS_URL_SHA256 "" CACHE STRING
    "SHA-256 of GRANFLOW_KOKKOSKERNELS_URL (empty: not checked)")

# _gf_archive_args(<out> <file name> <local sha> <url> <url sha>): URL [URL_HASH] arguments.
function(_gf_archive_args out file sha url url_sha)
  if(GRANFLOW_THIRD_PARTY_DIR)
    set(_f "${GRANFLOW_THIRD_PARTY_DIR}/${file}")
    if(NOT EXISTS "${_f}")
      message(FATAL_ERROR "granflow: GRANFLOW_THIRD_PARTY_DIR=${GRANFLOW_THIRD_PARTY_DIR} has no ${file} "
                          "(empty it to download from GitHub)")
    endif()
    # Checked here as well as by FetchContent so a wrong archive stops the configure with its name.
    file(SHA256 "${_f}" _h)
    if(NOT _h STREQUAL sha)
      message(FATAL_ERROR "granflow: ${_f} has SHA-256 ${_h}, expected ${sha}")
    endif()
    set(${out} URL "${_f}" URL_HASH SHA256=${sha} PARENT_SCOPE)
    message(STATUS "granflow: ${file} from ${GRANFLOW_THIRD_PARTY_DIR} (SHA-256 checked)")
  else()
    if(url_sha)
      set(${out} URL "${url}" URL_HASH SHA256=${url_sha} PARENT_SCOPE)
    else()
      set(${out} URL "${url}" PARENT_SCOPE)
    endif()
    message(STATUS "granflow: ${file} from ${url}")
  endif()
endfunction()

_gf_archive_args(_gf_kokkos_src "kokkos-${GRANFLOW_KOKKOS_FETCH_VERSION}.tar.gz" "${GRANFLOW_KOKKOS_SHA256}"
                 "${GRANFLOW_KOKKOS_URL}" "${GRANFLOW_KOKKOS_URL_SHA256}")
_gf_archive_args(_gf_kk_src "kokkos-kernels-${GRANFLOW_KOKKOS_FETCH_VERSION}.tar.gz"
                 "${GRANFLOW_KOKKOSKERNELS_SHA256}" "${GRANFLOW_KOKKOSKERNELS_URL}"
                 "${GRANFLOW_KOKKOSKERNELS_URL_SHA256}")

# Kokkos: OpenMP + Serial, no deprecated code, nothing but the library.
set(Kokkos_ENABLE_SERIAL ON CACHE BOOL "")
set(Kokkos_ENABLE_OPENMP ON CACHE BOOL "")
set(Kokkos_ENABLE_DEPRECATED_CODE_4 OFF CACHE BOOL "")
set(Kokkos_ENABLE_DEPRECATION_WARNINGS OFF CACHE BOOL "")
set(Kokkos_ENABLE_TESTS OFF CACHE BOOL "")
set(Kokkos_ENABLE_EXAMPLES OFF CACHE BOOL "")
set(Kokkos_ENABLE_BENCHMARKS OFF CACHE BOOL "")

# Kokkos Kernels: BLAS and Sparse (Sparse switches on Batched, LAPACK and Graph itself: upstream
# dependency), ETI for double / int ordinal / int offset / LayoutLeft / HostSpace, no TPLs.
set(KokkosKernels_ENABLE_ALL_COMPONENTS OFF CACHE BOOL "")
set(KokkosKernels_ENABLE_COMPONENT_BLAS ON CACHE BOOL "")
set(KokkosKernels_ENABLE_COMPONENT_SPARSE ON CACHE BOOL "")
set(KokkosKernels_ENABLE_COMPONENT_ODE OFF CACHE BOOL "")
# ETI for the OpenMP (or CUDA) execution space only: Kokkos::Serial calls (the bag's small-mesh
# path) instantiate in the calling translation unit instead. Instantiating both host spaces
# doubles the library's build (measured in src/README.md, The OpenMP build).
set(KokkosKernels_INST_EXECSPACE_SERIAL OFF CACHE BOOL "")
foreach(_t DOUBLE ORDINAL_INT OFFSET_INT LAYOUTLEFT)
  set(KokkosKernels_INST_${_t} ON CACHE BOOL "")
endforeach()
foreach(_t FLOAT HALF BHALF COMPLEX_DOUBLE COMPLEX_FLOAT ORDINAL_INT64_T OFFSET_SIZE_T LAYOUTRIGHT)
  set(KokkosKernels_INST_${_t} OFF CACHE BOOL "")
endforeach()
foreach(_t BLAS LAPACK MKL CBLAS LAPACKE ARMPL MAGMA CUBLAS CUSPARSE CUSOLVER SUPERLU CHOLMOD METIS)
  set(KokkosKernels_ENABLE_TPL_${_t} OFF CACHE BOOL "")
endforeach()
set(KokkosKernels_ENABLE_TESTS OFF CACHE BOOL "")
set(KokkosKernels_ENABLE_EXAMPLES OFF CACHE BOOL "")
set(KokkosKernels_ENABLE_PERFTESTS OFF CACHE BOOL "")
set(KokkosKernels_ENABLE_BENCHMARK OFF CACHE BOOL "")
set(KokkosKernels_ENABLE_DOCS OFF CACHE BOOL "")

# Kokkos 4.6.01 calls CUDA runtime functions whose signatures CUDA 13 changed: patched at unpack
# time, and only in a CUDA build (the OpenMP build uses the archive as it is).
set(_gf_kokkos_patch "")
if(Kokkos_ENABLE_CUDA)
  set(_gf_kokkos_patch PATCH_COMMAND ${CMAKE_COMMAND} -P
                       ${CMAKE_CURRENT_LIST_DIR}/patches/kokkos-4.6.01-cuda13.cmake)
endif()
FetchContent_Declare(Kokkos ${_gf_kokkos_src} DOWNLOAD_EXTRACT_TIMESTAMP TRUE ${_gf_kokkos_patch})
FetchContent_Declare(KokkosKernels ${_gf_kk_src} DOWNLOAD_EXTRACT_TIMESTAMP TRUE)
FetchContent_MakeAvailable(Kokkos KokkosKernels)

# The version and devices as the Kokkos tree itself states them (not visible from a subproject).
FetchContent_GetProperties(Kokkos SOURCE_DIR _gf_kokkos_dir)
file(STRINGS "${_gf_kokkos_dir}/CMakeLists.txt" _gf_v REGEX "^set\\(Kokkos_VERSION_(MAJOR|MINOR|PATCH) [0-9]+\\)")
string(REGEX REPLACE ".*MAJOR ([0-9]+).*MINOR ([0-9]+).*PATCH ([0-9]+).*" "\\1.\\2.\\3" GRANFLOW_KOKKOS_VERSION "${_gf_v}")
set(_gf_devs "")
foreach(_d SERIAL OPENMP THREADS CUDA HIP SYCL)
  if(Kokkos_ENABLE_${_d})
    list(APPEND _gf_devs ${_d})
  endif()
endforeach()
message(STATUS "granflow: Kokkos ${GRANFLOW_KOKKOS_VERSION} and Kokkos Kernels built from source "
               "(${_gf_kokkos_dir}); devices: ${_gf_devs}")

add_library(granflow_kokkos INTERFACE)
add_library(granflow::kokkos ALIAS granflow_kokkos)
target_link_libraries(granflow_kokkos INTERFACE Kokkos::kokkos)
add_library(granflow_kokkoskernels INTERFACE)
add_library(granflow::kokkoskernels ALIAS granflow_kokkoskernels)
target_link_libraries(granflow_kokkoskernels INTERFACE Kokkos::kokkoskernels granflow_kokkos)
