# SPDX-License-Identifier: BSD-3-Clause
# Finds Kokkos and Kokkos Kernels and exposes them as granflow::kokkos / granflow::kokkoskernels.
#
# Debian's libtrilinos-kokkos-dev (Kokkos 3.4.1, TriBITS export) ships a Kokkos::kokkos target
# whose INTERFACE_INCLUDE_DIRECTORIES is /usr/lib/include (non-existent); the headers live in
# /usr/include/trilinos, and no Kokkos::kokkoskernels target exists. We never touch the system
# files: when an imported target carries an include directory that does not exist, we build our
# own interface target from the package variables instead. A regular Kokkos 3.4-4.x install given
# with -DKokkos_ROOT / CMAKE_PREFIX_PATH is used through its own targets unchanged.

find_package(Kokkos REQUIRED)
find_package(KokkosKernels REQUIRED)

set(GRANFLOW_KOKKOS_VERSION "${Kokkos_VERSION}")
message(STATUS "granflow: Kokkos ${Kokkos_VERSION} from ${Kokkos_DIR}")
message(STATUS "granflow: Kokkos Kernels ${KokkosKernels_VERSION} from ${KokkosKernels_DIR}")
# A Kokkos 4.x given by Kokkos_ROOT alone still finds Debian's Kokkos Kernels 3.4 (whose export
# sets no version): refuse the mix instead of failing obscurely at compile or link time.
if(Kokkos_VERSION VERSION_GREATER_EQUAL 4.0)
  string(REGEX MATCH "^[0-9]+\\.[0-9]+" _kk_mm "${KokkosKernels_VERSION}")
  string(REGEX MATCH "^[0-9]+\\.[0-9]+" _k_mm "${Kokkos_VERSION}")
  if(NOT _kk_mm STREQUAL _k_mm)
    message(FATAL_ERROR "granflow: Kokkos ${Kokkos_VERSION} (${Kokkos_DIR}) with Kokkos Kernels "
                        "'${KokkosKernels_VERSION}' (${KokkosKernels_DIR}): give KokkosKernels_ROOT (or "
                        "CMAKE_PREFIX_PATH) for the matching Kokkos Kernels install")
  endif()
endif()
if(Kokkos_DEVICES)
  message(STATUS "granflow: Kokkos devices: ${Kokkos_DEVICES}")
endif()

function(_granflow_target_includes_ok tgt out)
  set(ok TRUE)
  get_target_property(_inc ${tgt} INTERFACE_INCLUDE_DIRECTORIES)
  if(_inc)
    foreach(d IN LISTS _inc)
      if(NOT d MATCHES "\\$<" AND NOT EXISTS "${d}")
        set(ok FALSE)
      endif()
    endforeach()
  endif()
  set(${out} ${ok} PARENT_SCOPE)
endfunction()

# Real paths of a package's include directories (the TriBITS export uses ../../../../ paths).
function(_granflow_real_dirs out)
  set(dirs "")
  foreach(d IN LISTS ARGN)
    get_filename_component(_d "${d}" REALPATH)
    list(APPEND dirs "${_d}")
  endforeach()
  set(${out} ${dirs} PARENT_SCOPE)
endfunction()

add_library(granflow_kokkos INTERFACE)
add_library(granflow::kokkos ALIAS granflow_kokkos)
add_library(granflow_kokkoskernels INTERFACE)
add_library(granflow::kokkoskernels ALIAS granflow_kokkoskernels)

set(_kokkos_ok FALSE)
if(TARGET Kokkos::kokkos)
  _granflow_target_includes_ok(Kokkos::kokkos _kokkos_ok)
endif()

if(_kokkos_ok)
  target_link_libraries(granflow_kokkos INTERFACE Kokkos::kokkos)
else()
  # TriBITS-style export (Debian): rebuild the usage requirements from the package variables.
  message(STATUS "granflow: Kokkos::kokkos has a broken include path; using Kokkos_INCLUDE_DIRS="
                 "${Kokkos_INCLUDE_DIRS}")
  _granflow_real_dirs(_inc ${Kokkos_INCLUDE_DIRS})
  target_include_directories(granflow_kokkos SYSTEM INTERFACE ${_inc})
  foreach(lib IN LISTS Kokkos_LIBRARIES)
    if(TARGET ${lib})
      target_link_libraries(granflow_kokkos INTERFACE ${lib})
    else()
      find_library(_gf_lib_${lib} NAMES ${lib} HINTS ${Kokkos_LIBRARY_DIRS} REQUIRED)
      target_link_libraries(granflow_kokkos INTERFACE ${_gf_lib_${lib}})
    endif()
  endforeach()
  target_compile_features(granflow_kokkos INTERFACE cxx_std_17)
endif()

if(TARGET Kokkos::kokkoskernels)
  target_link_libraries(granflow_kokkoskernels INTERFACE Kokkos::kokkoskernels granflow_kokkos)
else()
  _granflow_real_dirs(_inc ${KokkosKernels_INCLUDE_DIRS})
  target_include_directories(granflow_kokkoskernels SYSTEM INTERFACE ${_inc})
  foreach(lib IN LISTS KokkosKernels_LIBRARIES)
    if(TARGET ${lib})
      target_link_libraries(granflow_kokkoskernels INTERFACE ${lib})
    endif()
  endforeach()
  target_link_libraries(granflow_kokkoskernels INTERFACE granflow_kokkos)
endif()
