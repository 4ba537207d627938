// SPDX-License-Identifier: BSD-3-Clause
// Cell gradients of multi-class fields: Green–Gauss (linear face interpolation) and weighted
// least squares. Both gather over each cell's faces (no atomics). Boundary faces act as
// zero-gradient: Green–Gauss uses the owner value there, least squares adds the face as a
// constraint with zero difference, which also keeps the 3x3 system regular on one-cell-thick
// 1D/2D meshes.
#pragma once

#include "kernels/mesh_views.hpp"

namespace granflow::kernels {

enum class GradientScheme { GreenGauss, LeastSquares };

template <class FC>
KOKKOS_INLINE_FUNCTION Index other_cell(const FC& fc, Index f, Index c) {
  return fc(f, 0) == c ? fc(f, 1) : fc(f, 0);
}

template <class E>
inline void green_gauss_gradient(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstCellFieldIn<MemOf<E>>& q,
                                 const GradFieldIn<MemOf<E>>& grad) {
  const Index ncls = static_cast<Index>(q.extent(1));
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  auto fc = m.face_cells;
  auto area = m.face_area;
  auto nrm = m.face_normal;
  auto xf = m.face_centroid;
  auto xc = m.cell_centroid;
  auto vol = m.cell_volume;
  Kokkos::parallel_for(
      GF_LABEL("gradient_green_gauss"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c) {
        for (Index k = 0; k < ncls; ++k) {
          Real g[3] = {0, 0, 0};
          for (Index j = off(c); j < off(c + 1); ++j) {
            const Index f = cf(j);
            const Index n = other_cell(fc, f, c);
            Real qf = q(c, k);
            if (n >= 0) {
              Real dc = 0, dn = 0;
              for (int d = 0; d < 3; ++d) {
                dc += (xf(f, d) - xc(c, d)) * (xf(f, d) - xc(c, d));
                dn += (xf(f, d) - xc(n, d)) * (xf(f, d) - xc(n, d));
              }
              dc = math::sqrt(dc);
              dn = math::sqrt(dn);
              qf = (dn * q(c, k) + dc * q(n, k)) / (dc + dn);
            }
            const Real s = sg(j) * area(f) * qf;
            for (int d = 0; d < 3; ++d) g[d] += s * nrm(f, d);
          }
          for (int d = 0; d < 3; ++d) grad(c, k, d) = g[d] / vol(c);
        }
      });
}

// The least-squares normal matrix of each owned cell, inverted: per cell its cofactors c00, c01,
// c02, c11, c12, c22 and 1/det (0 for a singular matrix), in that order. It depends on the mesh
// only, so a solver computes it once (least_squares_geometry) and every gradient reuses it.
template <class M>
using LsqGeometryIn = Kokkos::View<Real* [7], Layout, M>;

template <class MV>
KOKKOS_INLINE_FUNCTION void least_squares_matrix(const MV& m, const Index c, Real* g) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto fc = m.face_cells;
  auto xf = m.face_centroid;
  auto xc = m.cell_centroid;
  // Symmetric normal matrix, assembled once per cell and shared by all classes.
  Real a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0;
  for (Index j = off(c); j < off(c + 1); ++j) {
    const Index f = cf(j);
    const Index n = other_cell(fc, f, c);
    Real d[3];
    for (int e = 0; e < 3; ++e) d[e] = (n >= 0 ? xc(n, e) : xf(f, e)) - xc(c, e);
    const Real w = 1.0 / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    a00 += w * d[0] * d[0];
    a01 += w * d[0] * d[1];
    a02 += w * d[0] * d[2];
    a11 += w * d[1] * d[1];
    a12 += w * d[1] * d[2];
    a22 += w * d[2] * d[2];
  }
  g[0] = a11 * a22 - a12 * a12;
  g[1] = a02 * a12 - a01 * a22;
  g[2] = a01 * a12 - a02 * a11;
  g[3] = a00 * a22 - a02 * a02;
  g[4] = a01 * a02 - a00 * a12;
  g[5] = a00 * a11 - a01 * a01;
  const Real det = a00 * g[0] + a01 * g[1] + a02 * g[2];
  g[6] = det != 0 ? 1.0 / det : 0.0;
}

template <class E>
inline void least_squares_geometry(const E& exec, const MeshViewsIn<MemOf<E>>& m, const LsqGeometryIn<MemOf<E>>& geo) {
  Kokkos::parallel_for(
      GF_LABEL("gradient_least_squares_geometry"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned), KOKKOS_LAMBDA(const Index c) {
        Real g[7];
        least_squares_matrix(m, c, g);
        for (int i = 0; i < 7; ++i) geo(c, i) = g[i];
      });
}

// NK > 0: the class count at compile time (one block of NK right-hand sides in registers);
// NK = 0: blocks of 8 classes. The same arithmetic in the same order either way.
template <int NK, class E>
inline void least_squares_gradient_n(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstCellFieldIn<MemOf<E>>& q,
                                     const GradFieldIn<MemOf<E>>& grad, const LsqGeometryIn<MemOf<E>>& geo) {
  const Index ncls = NK > 0 ? NK : static_cast<Index>(q.extent(1));
  const bool cached = geo.extent(0) > 0;
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto fc = m.face_cells;
  auto xc = m.cell_centroid;
  Kokkos::parallel_for(
      GF_LABEL("gradient_least_squares"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c) {
        Real g[7];
        if (cached)
          for (int i = 0; i < 7; ++i) g[i] = geo(c, i);
        else
          least_squares_matrix(m, c, g);
        const Real c00 = g[0], c01 = g[1], c02 = g[2], c11 = g[3], c12 = g[4], c22 = g[5], inv = g[6];
        // Right-hand sides for a block of classes per pass over the faces (CSR read once per block).
        constexpr Index kB = NK > 0 ? NK : 8;
        for (Index k0 = 0; k0 < ncls; k0 += kB) {
          const Index nb = NK > 0 ? NK : (ncls - k0 < kB ? ncls - k0 : kB);
          Real b[kB][3];
          for (Index bk = 0; bk < nb; ++bk) b[bk][0] = b[bk][1] = b[bk][2] = 0;
          for (Index j = off(c); j < off(c + 1); ++j) {
            const Index f = cf(j);
            const Index n = other_cell(fc, f, c);
            if (n < 0) continue;  // boundary: zero difference
            Real d[3];
            for (int e = 0; e < 3; ++e) d[e] = xc(n, e) - xc(c, e);
            const Real w = 1.0 / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            for (Index bk = 0; bk < nb; ++bk) {
              const Real dq = w * (q(n, k0 + bk) - q(c, k0 + bk));
              for (int e = 0; e < 3; ++e) b[bk][e] += dq * d[e];
            }
          }
          for (Index bk = 0; bk < nb; ++bk) {
            const Index k = k0 + bk;
            grad(c, k, 0) = inv * (c00 * b[bk][0] + c01 * b[bk][1] + c02 * b[bk][2]);
            grad(c, k, 1) = inv * (c01 * b[bk][0] + c11 * b[bk][1] + c12 * b[bk][2]);
            grad(c, k, 2) = inv * (c02 * b[bk][0] + c12 * b[bk][1] + c22 * b[bk][2]);
          }
        }
      });
}

// geo: the cells' inverted matrices from least_squares_geometry, or empty to assemble them here
// (the same numbers either way, so the same gradient bits).
template <class E>
inline void least_squares_gradient(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstCellFieldIn<MemOf<E>>& q,
                                   const GradFieldIn<MemOf<E>>& grad,
                                   const LsqGeometryIn<MemOf<E>>& geo = LsqGeometryIn<MemOf<E>>()) {
  with_class_count(q.extent(1), [&](auto nk) { least_squares_gradient_n<decltype(nk)::value>(exec, m, q, grad, geo); });
}

// lsq: least_squares_geometry's matrices (or empty) for the least-squares scheme.
template <class E>
inline void cell_gradient(const E& exec, GradientScheme s, const MeshViewsIn<MemOf<E>>& m, const ConstCellFieldIn<MemOf<E>>& q,
                          const GradFieldIn<MemOf<E>>& grad, const LsqGeometryIn<MemOf<E>>& lsq = LsqGeometryIn<MemOf<E>>()) {
  if (s == GradientScheme::GreenGauss)
    green_gauss_gradient(exec, m, q, grad);
  else
    least_squares_gradient(exec, m, q, grad, lsq);
}

}  // namespace granflow::kernels
