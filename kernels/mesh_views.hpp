// SPDX-License-Identifier: BSD-3-Clause
// The read-only mesh Views a kernel needs, bundled so kernels do not depend on core/mesh.hpp.
#pragma once

#include <cstddef>
#include <type_traits>

#include "core/types.hpp"

namespace granflow {

// M: the memory space of the Views (core/types.hpp, MemOf); MeshViews is the default one.
template <class M>
struct MeshViewsIn {
  ConstScalarFieldIn<M> cell_volume;
  ConstVecFieldIn<M> cell_centroid;
  ConstScalarFieldIn<M> face_area;
  ConstVecFieldIn<M> face_normal;
  ConstVecFieldIn<M> face_centroid;
  ConstFaceCellsViewIn<M> face_cells;
  ConstIndexViewIn<M> cell_face_offsets;
  ConstIndexViewIn<M> cell_faces;
  ConstScalarFieldIn<M> cell_face_sign;
  Index n_owned = 0;
  Index n_local = 0;
  Index n_faces = 0;
  Index n_interior_faces = 0;
};

using MeshViews = MeshViewsIn<MemSpace>;

namespace kernels {
// Calls f(std::integral_constant<int, N>) with N the class count n for n = 1..5 (kernels
// instantiated for it unroll their class loops into registers), N = 0 (any count) otherwise.
template <class F>
inline void with_class_count(std::size_t n, F&& f) {
  switch (n) {
    case 1: f(std::integral_constant<int, 1>{}); break;
    case 2: f(std::integral_constant<int, 2>{}); break;
    case 3: f(std::integral_constant<int, 3>{}); break;
    case 4: f(std::integral_constant<int, 4>{}); break;
    case 5: f(std::integral_constant<int, 5>{}); break;
    default: f(std::integral_constant<int, 0>{}); break;
  }
}

// The upwind (C) and downwind (D) cells of interior face f for the face flux u.
struct UpDown {
  Index C, D;
};
template <class FC>
KOKKOS_INLINE_FUNCTION UpDown upwind_cells(const FC& fc, const Real u, const Index f) {
  return u >= 0 ? UpDown{fc(f, 0), fc(f, 1)} : UpDown{fc(f, 1), fc(f, 0)};
}

// Distance between the centroids of a face's cells a and b along its unit normal (> 0 on a
// valid mesh; floored at 1e-300).
template <class MV>
KOKKOS_INLINE_FUNCTION Real face_normal_distance(const MV& m, Index f, Index a, Index b) {
  Real dn = 0;
  for (int d = 0; d < 3; ++d) dn += (m.cell_centroid(b, d) - m.cell_centroid(a, d)) * m.face_normal(f, d);
  return dn > 1e-300 ? dn : 1e-300;
}

// Sum of the outgoing volume fluxes of cell c [m^3/s] (U: face fluxes, owner to neighbour).
template <class MV, class UV>
KOKKOS_INLINE_FUNCTION Real cell_outflow(const MV& m, const UV& U, Index c) {
  Real out = 0;
  for (Index j = m.cell_face_offsets(c); j < m.cell_face_offsets(c + 1); ++j)
    out += math::max(m.cell_face_sign(j) * U(m.cell_faces(j)), 0.0);
  return out;
}
}  // namespace kernels

}  // namespace granflow
