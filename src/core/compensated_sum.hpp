// SPDX-License-Identifier: BSD-3-Clause
// Compensated (Neumaier) summation for monitors and summaries: a plain sum of N terms carries a
// rounding error that grows with N and depends on the order of the additions, so the same sum
// over 2 M cells split over 1 or 2 ranks differs by ~1e-12 relative. A running compensation term
// keeps the error at about one rounding of the result whatever N and the order (for terms of one
// sign, as volumes and masses are), so decomposed runs agree with the 1-rank run to ~1e-16.
//
// CompensatedSum is the accumulator (host or device); NeumaierSum the Kokkos reducer over it
// (Kokkos 3.4 to 4.x: both join signatures).
#pragma once

#include "core/types.hpp"

namespace granflow {

struct CompensatedSum {
  Real s = 0, c = 0;
  KOKKOS_INLINE_FUNCTION void add(const Real x) {
    const Real t = s + x;
    c += math::fabs(s) >= math::fabs(x) ? (s - t) + x : (x - t) + s;
    s = t;
  }
  KOKKOS_INLINE_FUNCTION void add(const CompensatedSum& o) {
    add(o.s);
    c += o.c;
  }
  KOKKOS_INLINE_FUNCTION Real value() const { return s + c; }
};

template <class Space = Kokkos::HostSpace>  // where the result lives (a host scalar here)
struct NeumaierSum {
  using reducer = NeumaierSum;
  using value_type = CompensatedSum;
  using result_view_type = Kokkos::View<value_type, Space, Kokkos::MemoryUnmanaged>;

  value_type& value;
  KOKKOS_INLINE_FUNCTION explicit NeumaierSum(value_type& v) : value(v) {}
  KOKKOS_INLINE_FUNCTION void join(value_type& dest, const value_type& src) const { dest.add(src); }
  KOKKOS_INLINE_FUNCTION void join(volatile value_type& dest, const volatile value_type& src) const {
    value_type d, s;
    d.s = dest.s;
    d.c = dest.c;
    s.s = src.s;
    s.c = src.c;
    d.add(s);
    dest.s = d.s;
    dest.c = d.c;
  }
  KOKKOS_INLINE_FUNCTION void init(value_type& v) const {
    v.s = 0;
    v.c = 0;
  }
  KOKKOS_INLINE_FUNCTION value_type& reference() const { return value; }
  KOKKOS_INLINE_FUNCTION result_view_type view() const { return result_view_type(&value); }
  KOKKOS_INLINE_FUNCTION bool references_scalar() const { return true; }
};

}  // namespace granflow
