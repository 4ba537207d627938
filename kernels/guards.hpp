// SPDX-License-Identifier: BSD-3-Clause
// One fused reduction that checks a (cell, class) fraction field every step: the first NaN/Inf,
// the most negative value and the most overfull cell (sum over classes above phi_max), each with
// its cell and class, so the caller can report field, cell, position and time.
#pragma once

#include "kernels/mesh_views.hpp"

namespace granflow::kernels {

struct FieldCheck {
  Real min_value;
  Index min_cell;
  int min_class;
  Real max_sum;
  Index max_cell;
  Index bad_cell;  // first non-finite value (lowest cell index), -1 if none
  int bad_class;
};

template <class M = MemSpace>
struct FieldCheckFunctor {
  using value_type = FieldCheck;
  Kokkos::View<const Real**, ClassLayout, M> q;

  KOKKOS_INLINE_FUNCTION void init(value_type& v) const {
    v.min_value = 1e300;
    v.min_cell = -1;
    v.min_class = -1;
    v.max_sum = -1e300;
    v.max_cell = -1;
    v.bad_cell = -1;
    v.bad_class = -1;
  }
  KOKKOS_INLINE_FUNCTION void operator()(const Index c, value_type& v) const {
    Real s = 0;
    for (Index k = 0; k < static_cast<Index>(q.extent(1)); ++k) {
      const Real x = q(c, k);
      if (!math::isfinite(x)) {
        if (v.bad_cell < 0 || c < v.bad_cell) {
          v.bad_cell = c;
          v.bad_class = k;
        }
        continue;
      }
      if (x < v.min_value) {
        v.min_value = x;
        v.min_cell = c;
        v.min_class = k;
      }
      s += x;
    }
    if (s > v.max_sum) {
      v.max_sum = s;
      v.max_cell = c;
    }
  }
  template <class V>
  KOKKOS_INLINE_FUNCTION static void join_impl(V& d, const V& s) {
    if (s.min_value < d.min_value) {
      d.min_value = s.min_value;
      d.min_cell = s.min_cell;
      d.min_class = s.min_class;
    }
    if (s.max_sum > d.max_sum) {
      d.max_sum = s.max_sum;
      d.max_cell = s.max_cell;
    }
    if (s.bad_cell >= 0 && (d.bad_cell < 0 || s.bad_cell < d.bad_cell)) {
      d.bad_cell = s.bad_cell;
      d.bad_class = s.bad_class;
    }
  }
  // Kokkos 3.x joins through volatile references, 4.x through plain ones.
  KOKKOS_INLINE_FUNCTION void join(volatile value_type& d, const volatile value_type& s) const { join_impl(d, s); }
  KOKKOS_INLINE_FUNCTION void join(value_type& d, const value_type& s) const { join_impl(d, s); }
};

template <class E>
inline FieldCheck check_fractions(const E& exec, const Kokkos::View<const Real**, ClassLayout, MemOf<E>>& q,
                                  Index n_owned) {
  FieldCheck r;
  Kokkos::parallel_reduce(GF_LABEL("guard_fractions"), Kokkos::RangePolicy<E>(exec, 0, n_owned),
                          FieldCheckFunctor<MemOf<E>>{q}, r);
  return r;
}

}  // namespace granflow::kernels
