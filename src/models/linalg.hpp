// SPDX-License-Identifier: BSD-3-Clause
// Kokkos Kernels sparse and BLAS-1 calls on a given execution space instance, for Kokkos Kernels
// 3.4 (Debian's) and 4.x. Needs granflow::kokkoskernels (granflow_models links it).
//
// Kokkos Kernels 4.2 added an execution-space-instance first argument to KokkosSparse::spmv, 4.1
// to the BLAS-1 calls (its CHANGELOG). Before that (3.4) each call runs on the default instance of
// the views' execution space, so the wrappers fence `exec` before the call (its pending kernels
// produced the inputs) and all spaces after it (what follows on `exec` reads the outputs). In
// Debian's Serial-only build both are Kokkos::Serial and the fences cost nothing.
#pragma once

#include <KokkosBlas1_axpby.hpp>
#include <KokkosBlas1_dot.hpp>
#include <KokkosBlas1_mult.hpp>
#include <KokkosBlas1_nrm2.hpp>
#include <KokkosKernels_config.h>
#include <KokkosSparse_CrsMatrix.hpp>
#include <KokkosSparse_spmv.hpp>

#include "core/types.hpp"

#if defined(KOKKOSKERNELS_VERSION) && KOKKOSKERNELS_VERSION >= 40200
#define GRANFLOW_KK_EXEC_INSTANCES 1
#else
#define GRANFLOW_KK_EXEC_INSTANCES 0
#endif

namespace granflow::linalg {

// Kokkos Kernels takes the execution space of a call from the matrix's and the vectors' device
// type (4.6 asserts that it matches the instance's), so each call views the same memory with
// Device<Exec, MemSpace>: Exec is ExecSpace or SmallExecSpace (core/types.hpp).
template <class Exec>
using Device = Kokkos::Device<Exec, MemSpace>;
template <class Exec>
using Vector = Kokkos::View<Real*, Layout, Device<Exec>>;
template <class Exec>
using ConstVector = Kokkos::View<const Real*, Layout, Device<Exec>>;
// The cell matrix: Real values, Index columns and row offsets.
template <class Exec>
using CrsMatrix = KokkosSparse::CrsMatrix<Real, Index, Device<Exec>, void, Index>;

namespace detail {
template <class Exec>
inline void before(const Exec& exec) {
#if !GRANFLOW_KK_EXEC_INSTANCES
  exec.fence();
#else
  (void)exec;
#endif
}
inline void after() {
#if !GRANFLOW_KK_EXEC_INSTANCES
  Kokkos::fence();  // the default instance of whichever space the views name
#endif
}
}  // namespace detail

// y = alpha A x + beta y (beta = 0: y is not read).
template <class Exec>
inline void spmv(const Exec& exec, Real alpha, const CrsMatrix<Exec>& A, const ConstScalarField& x, Real beta,
                 const ScalarField& y) {
  const ConstVector<Exec> xv = x;
  const Vector<Exec> yv = y;
  detail::before(exec);
#if GRANFLOW_KK_EXEC_INSTANCES
  KokkosSparse::spmv(exec, "N", alpha, A, xv, beta, yv);
#else
  KokkosSparse::spmv("N", alpha, A, xv, beta, yv);
#endif
  detail::after();
}

// x . y (returned to the host: the call completes the reduction).
template <class Exec>
inline Real dot(const Exec& exec, const ConstScalarField& x, const ConstScalarField& y) {
  const ConstVector<Exec> xv = x, yv = y;
  detail::before(exec);
#if GRANFLOW_KK_EXEC_INSTANCES
  return KokkosBlas::dot(exec, xv, yv);
#else
  return KokkosBlas::dot(xv, yv);
#endif
}

// ||x||_2
template <class Exec>
inline Real nrm2(const Exec& exec, const ConstScalarField& x) {
  const ConstVector<Exec> xv = x;
  detail::before(exec);
#if GRANFLOW_KK_EXEC_INSTANCES
  return KokkosBlas::nrm2(exec, xv);
#else
  return KokkosBlas::nrm2(xv);
#endif
}

// y = a x + b y
template <class Exec>
inline void axpby(const Exec& exec, Real a, const ConstScalarField& x, Real b, const ScalarField& y) {
  const ConstVector<Exec> xv = x;
  const Vector<Exec> yv = y;
  detail::before(exec);
#if GRANFLOW_KK_EXEC_INSTANCES
  KokkosBlas::axpby(exec, a, xv, b, yv);
#else
  KokkosBlas::axpby(a, xv, b, yv);
#endif
  detail::after();
}

// y = gamma y + alpha a .* x (elementwise; gamma = 0: y is not read).
template <class Exec>
inline void mult(const Exec& exec, Real gamma, const ScalarField& y, Real alpha, const ConstScalarField& a,
                 const ConstScalarField& x) {
  const Vector<Exec> yv = y;
  const ConstVector<Exec> av = a, xv = x;
  detail::before(exec);
#if GRANFLOW_KK_EXEC_INSTANCES
  KokkosBlas::mult(exec, gamma, yv, alpha, av, xv);
#else
  KokkosBlas::mult(gamma, yv, alpha, av, xv);
#endif
  detail::after();
}

}  // namespace granflow::linalg
