// SPDX-License-Identifier: BSD-3-Clause
// The Kokkos execution spaces this build has, as one list: the models the per-backend tests run
// on every space (tests/backends.hpp) are explicitly instantiated for each of these, and the
// tests take their type list from here. Serial only in Debian's Kokkos 3.4 build; Serial and
// OpenMP in an OpenMP build; plus Cuda where it is enabled. Each space uses its own memory space
// (core/types.hpp, MemOf); ExecSpace (the default) is always one of them.
#pragma once

#include <tuple>
#include <type_traits>

#include "core/types.hpp"

#ifdef KOKKOS_ENABLE_SERIAL
#define GRANFLOW_IF_SERIAL(X) X(Kokkos::Serial)
#else
#define GRANFLOW_IF_SERIAL(X)
#endif
#ifdef KOKKOS_ENABLE_OPENMP
#define GRANFLOW_IF_OPENMP(X) X(Kokkos::OpenMP)
#else
#define GRANFLOW_IF_OPENMP(X)
#endif
#ifdef KOKKOS_ENABLE_THREADS
#define GRANFLOW_IF_THREADS(X) X(Kokkos::Threads)
#else
#define GRANFLOW_IF_THREADS(X)
#endif
#ifdef KOKKOS_ENABLE_CUDA
#define GRANFLOW_IF_CUDA(X) X(Kokkos::Cuda)
#else
#define GRANFLOW_IF_CUDA(X)
#endif

// X(space) once per enabled execution space, in the order Serial, OpenMP, Threads, Cuda.
#define GRANFLOW_FOR_EACH_EXEC_SPACE(X) GRANFLOW_IF_SERIAL(X) GRANFLOW_IF_OPENMP(X) GRANFLOW_IF_THREADS(X) GRANFLOW_IF_CUDA(X)

namespace granflow {

#define GRANFLOW_EXEC_TUPLE_ITEM(S) , std::tuple<S>()
using ExecSpaceTuple = decltype(std::tuple_cat(std::tuple<>() GRANFLOW_FOR_EACH_EXEC_SPACE(GRANFLOW_EXEC_TUPLE_ITEM)));
#undef GRANFLOW_EXEC_TUPLE_ITEM

namespace detail {
template <class T, class Tuple>
struct TupleHas;
template <class T, class... S>
struct TupleHas<T, std::tuple<S...>> : std::bool_constant<(std::is_same_v<T, S> || ...)> {};
}  // namespace detail

static_assert(detail::TupleHas<ExecSpace, ExecSpaceTuple>::value,
              "core/exec_spaces.hpp: the default execution space is not in GRANFLOW_FOR_EACH_EXEC_SPACE; add it");

}  // namespace granflow
