// SPDX-License-Identifier: BSD-3-Clause
// Bound-preserving flux limiting for one forward-Euler (sub)step of the fraction transport:
// 0 <= f_i and sum_i f_i <= phi_max are kept by scaling face fluxes, never by clipping values.
//  - positivity: beta(c,k) scales what class k may take out of cell c through bulk fluxes so the
//    outflow never exceeds the content (after the volume-neutral drift exchange G).
//  - packing: alpha(c) scales all fluxes into c so the cell cannot overfill, counting what leaves
//    it in the same step. Because a cell's outflow can in turn be scaled by its receivers, alpha is
//    found by a monotone fixed-point iteration (alpha only decreases); it converges in a few sweeps
//    and usually the first sweep already finds alpha = 1 everywhere.
// Face factor: theta(f,k) = beta(donor,k) * alpha(receiver) (the product, so both budgets hold
// exactly: a min() would let more in than alpha planned for); the outside has factor 1.
#pragma once

#include "kernels/cell_update.hpp"
#include "kernels/mesh_views.hpp"

namespace granflow::kernels {

struct FaceEnds {
  Index donor, receiver;  // -1: outside the domain
};

template <class FC, class UV>
KOKKOS_INLINE_FUNCTION FaceEnds face_ends(const FC& fc, const UV& U, Index f) {
  return U(f) >= 0 ? FaceEnds{fc(f, 0), fc(f, 1)} : FaceEnds{fc(f, 1), fc(f, 0)};
}

// Returns the smallest beta (1: no class is limited anywhere, the common case).
template <class E>
inline Real positivity_factors(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstCellFieldIn<MemOf<E>>& q,
                               const ConstScalarFieldIn<MemOf<E>>& U, const Kokkos::View<const Real**, ClassLayout, MemOf<E>>& F,
                               const Kokkos::View<const Real**, ClassLayout, MemOf<E>>& G, Real dt,
                               const CellFieldIn<MemOf<E>>& beta) {
  const Index ncls = static_cast<Index>(q.extent(1));
  const bool has_g = G.extent(0) > 0;
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  auto vol = m.cell_volume;
  Real min_beta = 1;
  Kokkos::parallel_reduce(
      GF_LABEL("limiter_positivity"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c, Real& mb) {
        for (Index k0 = 0; k0 < ncls; k0 += kGatherBlock) {
          const Index nb = ncls - k0 < kGatherBlock ? ncls - k0 : kGatherBlock;
          Real out_bulk[kGatherBlock] = {}, out_ex[kGatherBlock] = {};
          for (Index j = off(c); j < off(c + 1); ++j) {
            const Index f = cf(j);
            const bool leaving = sg(j) * U(f) > 0;
            for (Index b = 0; b < nb; ++b) {
              if (leaving) out_bulk[b] += math::fabs(F(f, k0 + b));
              if (has_g) out_ex[b] += math::max(sg(j) * G(f, k0 + b), 0.0);
            }
          }
          for (Index b = 0; b < nb; ++b) {
            const Index k = k0 + b;
            const Real avail = q(c, k) * vol(c) / dt - out_ex[b];
            // out_bulk > 0 first: a class with round-off negative content and no outflow keeps beta = 1.
            const Real bk = (out_bulk[b] > 0 && out_bulk[b] > avail) ? math::max(avail, 0.0) / out_bulk[b] : 1.0;
            beta(c, k) = bk;
            if (bk < mb) mb = bk;
          }
        }
      },
      Kokkos::Min<Real>(min_beta));
  return min_beta;
}

// One sweep of the packing fixed point; returns the largest decrease of alpha in this sweep.
// unit_beta: every beta is 1 (not read); first: alpha_old is taken as 1 everywhere (not read).
template <class E>
inline Real packing_sweep(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstCellFieldIn<MemOf<E>>& q, const ConstScalarFieldIn<MemOf<E>>& U,
                          const Kokkos::View<const Real**, ClassLayout, MemOf<E>>& F, const ConstCellFieldIn<MemOf<E>>& beta,
                          const ConstScalarFieldIn<MemOf<E>>& alpha_old, const ScalarFieldIn<MemOf<E>>& alpha_new, Real phi_max, Real dt,
                          bool unit_beta, bool first) {
  const Index ncls = static_cast<Index>(q.extent(1));
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto fc = m.face_cells;
  auto vol = m.cell_volume;
  Real change = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("limiter_packing"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c, Real& ch) {
        Real phi = 0;
        for (Index k = 0; k < ncls; ++k) phi += q(c, k);
        Real in = 0, out = 0;
        for (Index j = off(c); j < off(c + 1); ++j) {
          const Index f = cf(j);
          const FaceEnds e = face_ends(fc, U, f);
          if (e.receiver == c) {
            for (Index k = 0; k < ncls; ++k)
              in += (e.donor >= 0 && !unit_beta ? beta(e.donor, k) : 1.0) * math::fabs(F(f, k));
          } else if (e.donor == c) {
            const Real ar = e.receiver >= 0 && !first ? alpha_old(e.receiver) : 1.0;
            for (Index k = 0; k < ncls; ++k) out += (unit_beta ? 1.0 : beta(c, k)) * ar * math::fabs(F(f, k));
          }
        }
        const Real space = (phi_max - phi) * vol(c) / dt + out;
        const Real a_old = first ? 1.0 : alpha_old(c);
        Real a = in > space ? math::max(space, 0.0) / in : 1.0;
        a = math::min(a, a_old);
        alpha_new(c) = a;
        const Real d = a_old - a;
        if (d > ch) ch = d;
      },
      Kokkos::Max<Real>(change));
  return change;
}

// F(f,k) *= beta(donor,k) * alpha(receiver) on all faces.
template <class E>
inline void apply_flux_factors(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstScalarFieldIn<MemOf<E>>& U,
                               const ConstCellFieldIn<MemOf<E>>& beta, const ConstScalarFieldIn<MemOf<E>>& alpha, const FaceFieldIn<MemOf<E>>& F) {
  const Index ncls = static_cast<Index>(F.extent(1));
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("limiter_apply"), Kokkos::RangePolicy<E>(exec, 0, m.n_faces), KOKKOS_LAMBDA(const Index f) {
        const FaceEnds e = face_ends(fc, U, f);
        const Real ar = e.receiver >= 0 ? alpha(e.receiver) : 1.0;
        for (Index k = 0; k < ncls; ++k) {
          const Real bd = e.donor >= 0 ? beta(e.donor, k) : 1.0;
          F(f, k) *= bd * ar;
        }
      });
}

}  // namespace granflow::kernels
