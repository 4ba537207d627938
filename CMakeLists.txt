# SPDX-License-Identifier: BSD-3-Clause
cmake_minimum_required(VERSION 3.18)
project(granflow VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRANFLOW_ENABLE_TESTS "Build the test suite" ON)
option(GRANFLOW_ENABLE_PERF "Build the perf/ benchmarks" ON)
# MPI domain decomposition: on by default when an MPI (C bindings) is found; the binary then still
# runs on one rank without any launcher. METIS is used for the partition when found.
find_package(MPI QUIET COMPONENTS C)
if(MPI_C_FOUND)
  set(_granflow_mpi_default ON)
else()
  set(_granflow_mpi_default OFF)
endif()
option(GRANFLOW_ENABLE_MPI "Build with MPI domain decomposition" ${_granflow_mpi_default})
option(GRANFLOW_ENABLE_FUZZ "Build the libFuzzer targets with ASan+UBSan (clang only)" OFF)
if(GRANFLOW_ENABLE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GRANFLOW_ENABLE_FUZZ needs clang (CC=clang CXX=clang++)")
  endif()
  # fuzzer-no-link instruments the libraries for coverage; only the targets link libFuzzer.
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()
# Developer aid: leave out sources (and tests) whose path matches this regex, e.g. to build one
# part of the tree while another is being edited. Empty in every normal build.
set(GRANFLOW_EXCLUDE_REGEX "" CACHE STRING "Regex of source paths to leave out (developer aid)")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
# Default: an installed Kokkos (Debian's 3.4 Serial). GRANFLOW_BUILD_KOKKOS=ON builds Kokkos and
# Kokkos Kernels 4.6.01 from source with the project instead (presets openmp, cuda).
option(GRANFLOW_BUILD_KOKKOS "Build Kokkos and Kokkos Kernels 4.6.01 from source (FetchContent)" OFF)
if(GRANFLOW_BUILD_KOKKOS)
  include(BundledKokkos)
else()
  include(GranflowKokkos)
endif()

find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)

# yaml-cpp 0.7 exports the plain target name; newer releases export yaml-cpp::yaml-cpp.
if(TARGET yaml-cpp::yaml-cpp)
  set(GRANFLOW_YAML yaml-cpp::yaml-cpp)
else()
  set(GRANFLOW_YAML yaml-cpp)
endif()

add_library(granflow_warnings INTERFACE)
target_compile_options(granflow_warnings INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wno-unused-parameter>)

# kernels/: pure functions of Views (header-only), depends on Kokkos and the types header.
add_library(granflow_kernels INTERFACE)
target_include_directories(granflow_kernels INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(granflow_kernels INTERFACE granflow::kokkos)
# The memory layout of the (cell, class) fields (src/core/types.hpp): auto = class-inner on host
# backends and class-outer on GPUs, as measured (perf/README.md); inner or outer force one.
set(GRANFLOW_CLASS_LAYOUT "auto" CACHE STRING "Layout of the (cell, class) fields: auto, inner or outer")
set_property(CACHE GRANFLOW_CLASS_LAYOUT PROPERTY STRINGS auto inner outer)
if(GRANFLOW_CLASS_LAYOUT STREQUAL "inner")
  target_compile_definitions(granflow_kernels INTERFACE GRANFLOW_CLASS_LAYOUT_INNER=1)
elseif(GRANFLOW_CLASS_LAYOUT STREQUAL "outer")
  target_compile_definitions(granflow_kernels INTERFACE GRANFLOW_CLASS_LAYOUT_OUTER=1)
elseif(NOT GRANFLOW_CLASS_LAYOUT STREQUAL "auto")
  message(FATAL_ERROR "GRANFLOW_CLASS_LAYOUT must be auto, inner or outer, got '${GRANFLOW_CLASS_LAYOUT}'")
endif()

function(granflow_library name dir)
  file(GLOB_RECURSE _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(GRANFLOW_EXCLUDE_REGEX)
    list(FILTER _src EXCLUDE REGEX "${GRANFLOW_EXCLUDE_REGEX}")
  endif()
  if(NOT _src)  # a layer with no sources yet still links as an (empty) library
    set(_src ${CMAKE_CURRENT_BINARY_DIR}/${name}_empty.cpp)
    file(WRITE ${_src} "// empty layer\n")
  endif()
  add_library(${name} STATIC ${_src})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE granflow_warnings)
endfunction()

granflow_library(granflow_core src/core)
target_link_libraries(granflow_core PUBLIC granflow_kernels granflow::kokkos)
if(GRANFLOW_ENABLE_MPI)
  find_package(MPI REQUIRED COMPONENTS C)
  # Only src/core/comm.cpp and halo.cpp include mpi.h; everything else talks to granflow::Comm.
  target_link_libraries(granflow_core PRIVATE MPI::MPI_C)  # static: consumers link it, no mpi.h for them
  # C bindings only (Open MPI/MPICH would otherwise pull in their deprecated C++ bindings).
  target_compile_definitions(granflow_core PRIVATE GRANFLOW_HAVE_MPI=1 OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  find_path(GRANFLOW_METIS_INCLUDE_DIR metis.h)
  find_library(GRANFLOW_METIS_LIBRARY metis)
  if(GRANFLOW_METIS_INCLUDE_DIR AND GRANFLOW_METIS_LIBRARY)
    target_include_directories(granflow_core PRIVATE ${GRANFLOW_METIS_INCLUDE_DIR})
    target_link_libraries(granflow_core PRIVATE ${GRANFLOW_METIS_LIBRARY})
    target_compile_definitions(granflow_core PRIVATE GRANFLOW_HAVE_METIS=1)
    message(STATUS "granflow: MPI ${MPI_C_VERSION} with METIS (${GRANFLOW_METIS_LIBRARY})")
  else()
    message(STATUS "granflow: MPI ${MPI_C_VERSION} without METIS: block partition only")
  endif()
else()
  message(STATUS "granflow: MPI off (one rank)")
endif()

granflow_library(granflow_io src/io)
target_link_libraries(granflow_io PUBLIC granflow_core ${GRANFLOW_YAML} nlohmann_json::nlohmann_json
                                         spdlog::spdlog fmt::fmt)
target_include_directories(granflow_io PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(granflow_io PRIVATE ${HDF5_C_LIBRARIES})
target_compile_definitions(granflow_io PRIVATE ${HDF5_DEFINITIONS})

granflow_library(granflow_models src/models)
target_link_libraries(granflow_models PUBLIC granflow_core granflow_io granflow::kokkoskernels)

granflow_library(granflow_scenes src/scenes)
target_link_libraries(granflow_scenes PUBLIC granflow_models granflow_io)

file(GLOB _app_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/app/*.cpp)
add_executable(granflow ${_app_src})
target_link_libraries(granflow PRIVATE granflow_scenes CLI11::CLI11 granflow_warnings ${HDF5_C_LIBRARIES})
target_include_directories(granflow PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(granflow PRIVATE GRANFLOW_VERSION="${PROJECT_VERSION}"
                                            GRANFLOW_CASES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/cases"
                                            GRANFLOW_KOKKOS_VERSION="${GRANFLOW_KOKKOS_VERSION}")

if(GRANFLOW_ENABLE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRANFLOW_ENABLE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(GRANFLOW_ENABLE_PERF)
  add_subdirectory(perf)
endif()
