// SPDX-License-Identifier: BSD-3-Clause
// The per-backend test list: every Kokkos execution space this build has (core/exec_spaces.hpp),
// as a GoogleTest type list. A per-backend suite is
//   template <class E> struct Transport : ::testing::Test {};
//   TYPED_TEST_SUITE(Transport, granflow_test::ExecSpaces);
// and its tests build their fields in MemOf<TypeParam>, the space's own memory (core/types.hpp).
// GoogleTest names them Transport/0.Name, Transport/1.Name, ...; gtest_discover_tests
// (tests/CMakeLists.txt) turns that into one ctest test per space carrying the type,
// Transport.Name<Kokkos::Serial>, Transport.Name<Kokkos::OpenMP>, ... (no name generator: CMake
// 3.25 only rewrites numbered type indices).
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <tuple>
#include <type_traits>
#include <utility>

#include "core/exec_spaces.hpp"

namespace granflow_test {

template <class Tuple>
struct ToTestTypes;
template <class... S>
struct ToTestTypes<std::tuple<S...>> {
  using type = ::testing::Types<S...>;
};

using ExecSpaces = ToTestTypes<granflow::ExecSpaceTuple>::type;
constexpr std::size_t kExecSpaceCount = std::tuple_size_v<granflow::ExecSpaceTuple>;

// The spaces that reach the default memory space (MemSpace): for code whose Views are still typed
// on MemSpace, such as the bag's implicit diffusion (models/caking/implicit_diffusion.hpp, which
// is instantiated for ExecSpace and SmallExecSpace). The same list as ExecSpaces in host builds;
// in a CUDA build only Cuda.
template <class Tuple>
struct ReachingDefaultMemory;
template <class... S>
struct ReachingDefaultMemory<std::tuple<S...>> {
  using type = decltype(std::tuple_cat(
      std::conditional_t<Kokkos::SpaceAccessibility<S, granflow::MemSpace>::accessible, std::tuple<S>, std::tuple<>>()...));
};
using ExecSpacesOnDefaultMemory = ToTestTypes<ReachingDefaultMemory<granflow::ExecSpaceTuple>::type>::type;

// f(space) for every space of the list, in list order (the first is the reference of the
// cross-space comparisons).
template <class F>
void for_each_space(F&& f) {
  std::apply([&](auto... s) { (f(s), ...); }, granflow::ExecSpaceTuple{});
}

// Host copy of any View (same layout, HostSpace).
template <class V>
auto host(const V& v) {
  return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
}

}  // namespace granflow_test

// Skips a cross-space comparison where the build has a single execution space (Debian's Serial
// Kokkos 3.4): there is nothing to compare with.
#define GRANFLOW_SKIP_IF_ONE_SPACE()                                                                   \
  do {                                                                                               \
    if (granflow_test::kExecSpaceCount < 2)                                                          \
      GTEST_SKIP() << "this build has one Kokkos execution space (" << granflow::ExecSpace::name()   \
                   << "): the cross-space comparison needs two";                                     \
  } while (0)
