// SPDX-License-Identifier: BSD-3-Clause
// The one header that names a Kokkos backend: execution/memory spaces, layouts, View aliases,
// labels, and device-callable math that works on Kokkos 3.4 (Experimental::) and 4.x.
#pragma once

#include <Kokkos_Core.hpp>
#include <cstdint>

namespace granflow {

using ExecSpace = Kokkos::DefaultExecutionSpace;
using MemSpace = ExecSpace::memory_space;
using HostExecSpace = Kokkos::DefaultHostExecutionSpace;
using HostMemSpace = Kokkos::HostSpace;
// LayoutLeft for per-cell and per-face Views: consecutive threads (cells, faces) read consecutive
// addresses on GPUs, and on the host a cell loop streams each array.
using Layout = Kokkos::LayoutLeft;
// The (cell, class), (face, class) and (cell, class, xyz) fields: class-outer (LayoutLeft, each
// class a contiguous array: coalesced on GPUs) or class-inner (LayoutRight, a cell's classes
// side by side: one cache line per cell on CPUs, whose kernels loop over the classes inside the
// cell loop). Chosen per backend by measurement (perf/README.md, "Layout"): class-inner on host
// backends, class-outer on GPUs; -DGRANFLOW_CLASS_LAYOUT=inner|outer (CMake) overrides it.
#if defined(GRANFLOW_CLASS_LAYOUT_INNER)
using ClassLayout = Kokkos::LayoutRight;
#elif defined(GRANFLOW_CLASS_LAYOUT_OUTER) || defined(KOKKOS_ENABLE_CUDA) || defined(KOKKOS_ENABLE_HIP) || \
    defined(KOKKOS_ENABLE_SYCL)
using ClassLayout = Kokkos::LayoutLeft;
#else
using ClassLayout = Kokkos::LayoutRight;
#endif

using Real = double;
using Index = int;  // cells/faces per rank: < 2^31

template <class T>
using DeviceView = Kokkos::View<T, Layout, MemSpace>;

// The field Views of memory space M: kernels and the models the per-backend tests instantiate
// (tests/backends.hpp) take an execution space E and use M = MemOf<E>, so a kernel launched on
// E only touches memory E reaches. The plain aliases below are these with M = MemSpace (the
// same types), which is what production code uses.
template <class E>
using MemOf = typename E::memory_space;
template <class M>
using ScalarFieldIn = Kokkos::View<Real*, Layout, M>;
template <class M>
using CellFieldIn = Kokkos::View<Real**, ClassLayout, M>;
template <class M>
using FaceFieldIn = Kokkos::View<Real**, ClassLayout, M>;
template <class M>
using VecFieldIn = Kokkos::View<Real* [3], Layout, M>;
template <class M>
using GradFieldIn = Kokkos::View<Real** [3], ClassLayout, M>;
template <class M>
using IndexViewIn = Kokkos::View<Index*, Layout, M>;
template <class M>
using FaceCellsViewIn = Kokkos::View<Index* [2], Layout, M>;
template <class M>
using ConstScalarFieldIn = Kokkos::View<const Real*, Layout, M>;
template <class M>
using ConstCellFieldIn = Kokkos::View<const Real**, ClassLayout, M>;
template <class M>
using ConstFaceFieldIn = Kokkos::View<const Real**, ClassLayout, M>;
template <class M>
using ConstGradFieldIn = Kokkos::View<const Real** [3], ClassLayout, M>;
template <class M>
using ConstVecFieldIn = Kokkos::View<const Real* [3], Layout, M>;
template <class M>
using ConstIndexViewIn = Kokkos::View<const Index*, Layout, M>;
template <class M>
using ConstFaceCellsViewIn = Kokkos::View<const Index* [2], Layout, M>;

using ScalarField = ScalarFieldIn<MemSpace>;        // one value per cell or face
using CellField = CellFieldIn<MemSpace>;            // (cell, class)
using FaceField = FaceFieldIn<MemSpace>;            // (face, class)
using VecField = VecFieldIn<MemSpace>;              // (cell or face, xyz)
using GradField = GradFieldIn<MemSpace>;            // (cell, class, xyz)
using IndexView = IndexViewIn<MemSpace>;
using FaceCellsView = FaceCellsViewIn<MemSpace>;    // owner, neighbour (<0: boundary)
using SignView = Kokkos::View<Real*, Layout, MemSpace>;  // +1 owner, -1 neighbour

using ConstScalarField = ConstScalarFieldIn<MemSpace>;
using ConstCellField = ConstCellFieldIn<MemSpace>;
using ConstVecField = ConstVecFieldIn<MemSpace>;
using ConstIndexView = ConstIndexViewIn<MemSpace>;
using ConstFaceCellsView = ConstFaceCellsViewIn<MemSpace>;

using CellPolicy = Kokkos::RangePolicy<ExecSpace>;

// Where small problems run. On a host-parallel default backend (OpenMP, Threads, HPX) every
// kernel launch is a fork/join of the thread pool: ~4 us at best with 2 threads (perf/bench_launch;
// 0.1 us on Serial) and ~85 us on average when the machine is busier than it has cores, because
// the join waits for the thread the OS runs last.
// A mesh of a few thousand cells does less work per kernel than that, so models with many small
// kernels per step (the bag model's CG) run such meshes on Kokkos::Serial, which reads the same
// host memory. Elsewhere (a Serial-only build, GPUs) it is ExecSpace.
#if defined(KOKKOS_ENABLE_SERIAL) &&                                                            \
    (defined(KOKKOS_ENABLE_DEFAULT_DEVICE_TYPE_OPENMP) || defined(KOKKOS_ENABLE_DEFAULT_DEVICE_TYPE_THREADS) || \
     defined(KOKKOS_ENABLE_DEFAULT_DEVICE_TYPE_HPX))
#define GRANFLOW_HAS_SMALL_EXEC_SPACE 1
using SmallExecSpace = Kokkos::Serial;
static_assert(Kokkos::SpaceAccessibility<SmallExecSpace, MemSpace>::accessible,
              "SmallExecSpace must reach the default memory space");
#else
#define GRANFLOW_HAS_SMALL_EXEC_SPACE 0
using SmallExecSpace = ExecSpace;
#endif

// Every kernel and allocation is labelled with the project prefix.
#define GF_LABEL(name) ("granflow::" name)

namespace math {
#if KOKKOS_VERSION >= 30700
#define GF_MATH_NS Kokkos
#else
#define GF_MATH_NS Kokkos::Experimental
#endif
KOKKOS_INLINE_FUNCTION Real sqrt(Real x) { return GF_MATH_NS::sqrt(x); }
KOKKOS_INLINE_FUNCTION Real cbrt(Real x) { return GF_MATH_NS::cbrt(x); }
KOKKOS_INLINE_FUNCTION Real fabs(Real x) { return GF_MATH_NS::fabs(x); }
KOKKOS_INLINE_FUNCTION Real exp(Real x) { return GF_MATH_NS::exp(x); }
KOKKOS_INLINE_FUNCTION Real log(Real x) { return GF_MATH_NS::log(x); }
KOKKOS_INLINE_FUNCTION Real pow(Real x, Real y) { return GF_MATH_NS::pow(x, y); }
KOKKOS_INLINE_FUNCTION Real sin(Real x) { return GF_MATH_NS::sin(x); }
KOKKOS_INLINE_FUNCTION Real cos(Real x) { return GF_MATH_NS::cos(x); }
KOKKOS_INLINE_FUNCTION Real tanh(Real x) { return GF_MATH_NS::tanh(x); }
KOKKOS_INLINE_FUNCTION Real atan2(Real y, Real x) { return GF_MATH_NS::atan2(y, x); }
KOKKOS_INLINE_FUNCTION Real erfc(Real x) { return GF_MATH_NS::erfc(x); }
KOKKOS_INLINE_FUNCTION bool isfinite(Real x) { return GF_MATH_NS::isfinite(x); }
#undef GF_MATH_NS
KOKKOS_INLINE_FUNCTION Real min(Real a, Real b) { return a < b ? a : b; }
KOKKOS_INLINE_FUNCTION Real max(Real a, Real b) { return a > b ? a : b; }
KOKKOS_INLINE_FUNCTION Real clamp01(Real a) { return a < 0 ? 0 : (a > 1 ? 1 : a); }
}  // namespace math

}  // namespace granflow
