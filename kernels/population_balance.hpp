// SPDX-License-Identifier: BSD-3-Clause
// Population-balance kernels: apply lower-triangular breakage operators X to mass (or volume)
// by class over a set of items (cells, pipe stations or sweep scenarios), m_out = X m_in, and the
// breakage source S = r (X - I) m used as S_i in the transport equation. Pure functions of Views.
#pragma once

#include <Kokkos_Core.hpp>

#include "core/types.hpp"

namespace granflow::kernels {

// Operators (op, i, j): X(op) maps class j to class i; lower triangular (class 0 coarsest).
template <class M>
using BreakageOperatorsIn = Kokkos::View<Real***, Layout, M>;
template <class M>
using ConstBreakageOperatorsIn = Kokkos::View<const Real***, Layout, M>;
using BreakageOperators = BreakageOperatorsIn<MemSpace>;
using ConstBreakageOperators = ConstBreakageOperatorsIn<MemSpace>;

// Row i of X m for one item, with X given by any 3-index accessor (View) and m by a 2-index one.
// Only j <= i contributes (lower triangular), summed in increasing j: the same order everywhere,
// so kernel and in-thread uses give bitwise identical results.
template <class XView, class MView>
KOKKOS_INLINE_FUNCTION Real breakage_row(const XView& x, int op, int i, const MView& m, int item) {
  Real s = 0.0;
  for (int j = 0; j <= i; ++j) s += x(op, i, j) * m(item, j);
  return s;
}

// The same product for one item held in registers: x is row-major n x n, m_in and m_out length n.
KOKKOS_INLINE_FUNCTION void breakage_apply_local(int n, const Real* x, const Real* m_in, Real* m_out) {
  for (int i = 0; i < n; ++i) {
    Real s = 0.0;
    for (int j = 0; j <= i; ++j) s += x[i * n + j] * m_in[j];
    m_out[i] = s;
  }
}

// m_out(e, i) = sum_{j<=i} X(op_of_item(e), i, j) m_in(e, j) over items x classes.
// m_out must not alias m_in.
template <class E>
inline void apply_breakage(const E& exec, const ConstBreakageOperatorsIn<MemOf<E>>& x, const ConstIndexViewIn<MemOf<E>>& op_of_item,
                           const ConstCellFieldIn<MemOf<E>>& m_in, const CellFieldIn<MemOf<E>>& m_out) {
  const int n_items = static_cast<int>(m_in.extent(0));
  const int n_classes = static_cast<int>(m_in.extent(1));
  // One thread per (item, class), items fastest: consecutive threads read consecutive items of
  // the LayoutLeft fields.
  Kokkos::parallel_for(
      GF_LABEL("population_balance_apply"), Kokkos::RangePolicy<E>(exec, 0, n_items * n_classes),
      KOKKOS_LAMBDA(const int idx) {
        const int e = idx % n_items;
        const int i = idx / n_items;
        m_out(e, i) = breakage_row(x, op_of_item(e), i, m_in, e);
      });
}

// Breakage source per unit time: S(e, i) = rate(e) * ((X m)(e, i) - m(e, i)), rate in 1/s (the
// frequency of breakage events, e.g. proportional to the shear work in a bin cell). Sums to zero
// over classes to round-off because every column of X sums to 1.
template <class E>
inline void breakage_source(const E& exec, const ConstBreakageOperatorsIn<MemOf<E>>& x, const ConstIndexViewIn<MemOf<E>>& op_of_item,
                            const ConstScalarFieldIn<MemOf<E>>& rate, const ConstCellFieldIn<MemOf<E>>& m, const CellFieldIn<MemOf<E>>& source) {
  const int n_items = static_cast<int>(m.extent(0));
  const int n_classes = static_cast<int>(m.extent(1));
  Kokkos::parallel_for(
      GF_LABEL("population_balance_source"), Kokkos::RangePolicy<E>(exec, 0, n_items * n_classes),
      KOKKOS_LAMBDA(const int idx) {
        const int e = idx % n_items;
        const int i = idx / n_items;
        source(e, i) = rate(e) * (breakage_row(x, op_of_item(e), i, m, e) - m(e, i));
      });
}

}  // namespace granflow::kernels
