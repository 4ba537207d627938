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
// LayoutLeft: for (cell, class) fields consecutive threads (cells) read consecutive addresses on
// GPUs; on the host the per-class loops are inside the cell loop and stream one class at a time.
using Layout = Kokkos::LayoutLeft;

using Real = double;
using Index = int;  // cells/faces per rank: < 2^31

template <class T>
using DeviceView = Kokkos::View<T, Layout, MemSpace>;

using ScalarField = Kokkos::View<Real*, Layout, MemSpace>;       // one value per cell or face
using CellField = Kokkos::View<Real**, Layout, MemSpace>;        // (cell, class)
using FaceField = Kokkos::View<Real**, Layout, MemSpace>;        // (face, class)
using VecField = Kokkos::View<Real* [3], Layout, MemSpace>;      // (cell or face, xyz)
using GradField = Kokkos::View<Real** [3], Layout, MemSpace>;    // (cell, class, xyz)
using IndexView = Kokkos::View<Index*, Layout, MemSpace>;
using FaceCellsView = Kokkos::View<Index* [2], Layout, MemSpace>;  // owner, neighbour (<0: boundary)
using SignView = Kokkos::View<Real*, Layout, MemSpace>;          // +1 owner, -1 neighbour

using ConstScalarField = Kokkos::View<const Real*, Layout, MemSpace>;
using ConstCellField = Kokkos::View<const Real**, Layout, MemSpace>;
using ConstVecField = Kokkos::View<const Real* [3], Layout, MemSpace>;
using ConstIndexView = Kokkos::View<const Index*, Layout, MemSpace>;
using ConstFaceCellsView = Kokkos::View<const Index* [2], Layout, MemSpace>;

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
