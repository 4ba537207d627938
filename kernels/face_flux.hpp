// SPDX-License-Identifier: BSD-3-Clause
// Face fluxes of the size-class fractions carried by the bulk volumetric face flux U (m^3/s,
// positive from owner to neighbour): first-order upwind or MUSCL with a TVD limiter in the
// unstructured r-factor form r = 2 grad(q_C).d_CD / (q_D - q_C) - 1 (reduces to the classic
// ratio of successive differences on uniform 1D grids). Boundary fluxes are separate kernels
// per patch kind, so the interior kernel never branches on boundary type.
#pragma once

#include "kernels/mesh_views.hpp"

namespace granflow::kernels {

enum class Limiter : int { Upwind = 0, Minmod = 1, VanLeer = 2, Superbee = 3 };

KOKKOS_INLINE_FUNCTION Real limiter_psi(Limiter l, Real r) {
  switch (l) {
    case Limiter::Upwind: return 0.0;
    case Limiter::Minmod: return math::max(0.0, math::min(1.0, r));
    case Limiter::VanLeer: return r > 0 ? 2.0 * r / (1.0 + r) : 0.0;
    case Limiter::Superbee: return math::max(0.0, math::max(math::min(2.0 * r, 1.0), math::min(r, 2.0)));
  }
  return 0.0;
}

// Face value seen from upwind cell C towards downwind cell D.
KOKKOS_INLINE_FUNCTION Real muscl_face_value(Limiter l, Real qc, Real qd, Real grad_dot_d) {
  const Real dq = qd - qc;
  if (l == Limiter::Upwind || dq == 0.0) return qc;
  const Real r = 2.0 * grad_dot_d / dq - 1.0;
  return qc + 0.5 * limiter_psi(l, r) * dq;
}

// F(f, k) = U(f) * q_face(f, k) on interior faces. `grad` may be empty for Limiter::Upwind.
template <class E>
inline void interior_flux(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstScalarFieldIn<MemOf<E>>& U,
                          const ConstCellFieldIn<MemOf<E>>& q, const Kokkos::View<const Real** [3], Layout, MemOf<E>>& grad,
                          Limiter lim, const FaceFieldIn<MemOf<E>>& F) {
  const Index ncls = static_cast<Index>(q.extent(1));
  auto fc = m.face_cells;
  auto xc = m.cell_centroid;
  Kokkos::parallel_for(
      GF_LABEL("face_flux_interior"), Kokkos::RangePolicy<E>(exec, 0, m.n_interior_faces),
      KOKKOS_LAMBDA(const Index f) {
        const Real u = U(f);
        const Index C = u >= 0 ? fc(f, 0) : fc(f, 1);
        const Index D = u >= 0 ? fc(f, 1) : fc(f, 0);
        for (Index k = 0; k < ncls; ++k) {
          Real gd = 0;
          if (lim != Limiter::Upwind)
            for (int d = 0; d < 3; ++d) gd += grad(C, k, d) * (xc(D, d) - xc(C, d));
          F(f, k) = u * muscl_face_value(lim, q(C, k), q(D, k), gd);
        }
      });
}

// Composition reconstruction (`transport.reconstruction: composition`): the solids flux of a face
// is the upwind one, u phi_C, and only the composition c_k = q_k / phi is reconstructed, so phi
// moves exactly as with upwind (a bulk-flow model's per-cell budgets on phi hold) while each
// class is carried at second order. Per face: the limited MUSCL value of every c_k from the
// upwind cell C (between c_C and c_D for any TVD limiter), normalised to sum 1, then blended
// towards c_C by one factor lambda in [0, 1] (a convex combination: every c >= 0, sum 1) so that
// no class leaves C faster than share / theta_C times its upwind rate, theta_C = dt sum_out u / V_C
// the share of C's content its outflow takes this stage: the class then loses at most `share` of
// itself. A downwind cell without material (phi <= phi_min) gets the upwind composition.
template <class E>
inline void composition_of(const E& exec, Index n, const ConstCellFieldIn<MemOf<E>>& q, Real phi_min, const CellFieldIn<MemOf<E>>& c) {
  const Index ncls = static_cast<Index>(q.extent(1));
  Kokkos::parallel_for(
      GF_LABEL("face_flux_composition"), Kokkos::RangePolicy<E>(exec, 0, n), KOKKOS_LAMBDA(const Index i) {
        Real phi = 0;
        for (Index k = 0; k < ncls; ++k) phi += q(i, k);
        for (Index k = 0; k < ncls; ++k) c(i, k) = phi > phi_min ? q(i, k) / phi : 0.0;
      });
}

// theta(c) = dt sum over c's faces of the outgoing volume flux / V_c (owned cells).
template <class E>
inline void outflow_share(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstScalarFieldIn<MemOf<E>>& U, Real dt,
                          const ScalarFieldIn<MemOf<E>>& theta) {
  Kokkos::parallel_for(
      GF_LABEL("face_flux_outflow_share"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned), KOKKOS_LAMBDA(const Index c) {
        theta(c) = cell_outflow(m, U, c) * dt / m.cell_volume(c);
      });
}

template <class E>
inline void interior_flux_composition(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstScalarFieldIn<MemOf<E>>& U,
                                      const ConstCellFieldIn<MemOf<E>>& q, const ConstCellFieldIn<MemOf<E>>& c,
                                      const Kokkos::View<const Real** [3], Layout, MemOf<E>>& grad, Limiter lim,
                                      const ConstScalarFieldIn<MemOf<E>>& theta, Real share, Real phi_min,
                                      const FaceFieldIn<MemOf<E>>& F) {
  constexpr int kMax = 16;
  const Index ncls = static_cast<Index>(q.extent(1));
  auto fc = m.face_cells;
  auto xc = m.cell_centroid;
  Kokkos::parallel_for(
      GF_LABEL("face_flux_interior_composition"), Kokkos::RangePolicy<E>(exec, 0, m.n_interior_faces),
      KOKKOS_LAMBDA(const Index f) {
        const Real u = U(f);
        const Index C = u >= 0 ? fc(f, 0) : fc(f, 1);
        const Index D = u >= 0 ? fc(f, 1) : fc(f, 0);
        Real phiC = 0, phiD = 0;
        for (Index k = 0; k < ncls; ++k) {
          phiC += q(C, k);
          phiD += q(D, k);
        }
        Real ch[kMax];
        Real sum = 0;
        const bool recon = u != 0.0 && phiC > phi_min && phiD > phi_min && ncls <= kMax;
        if (recon)
          for (Index k = 0; k < ncls; ++k) {
            Real gd = 0;
            for (int d = 0; d < 3; ++d) gd += grad(C, k, d) * (xc(D, d) - xc(C, d));
            ch[k] = muscl_face_value(lim, c(C, k), c(D, k), gd);
            sum += ch[k];
          }
        if (!recon || !(sum > 0)) {
          for (Index k = 0; k < ncls; ++k) F(f, k) = u * q(C, k);
          return;
        }
        // The blend: c_C + lambda (ch - c_C) <= c_C share / theta_C for every class.
        const Real th = theta(C);
        Real lambda = 1.0;
        for (Index k = 0; k < ncls; ++k) {
          ch[k] /= sum;
          const Real cc = c(C, k), up = ch[k] - cc;
          if (up <= 0) continue;
          const Real room = th > 0 ? cc * (share / th - 1.0) : up;
          lambda = math::min(lambda, room > 0 ? room / up : 0.0);
        }
        for (Index k = 0; k < ncls; ++k) F(f, k) = u * phiC * (c(C, k) + lambda * (ch[k] - c(C, k)));
      });
}

// Walls and symmetry planes: no flux of any class.
template <class E>
inline void zero_flux_patch(const E& exec, Index begin, Index end, const FaceFieldIn<MemOf<E>>& F) {
  const Index ncls = static_cast<Index>(F.extent(1));
  Kokkos::parallel_for(
      GF_LABEL("face_flux_wall"), Kokkos::RangePolicy<E>(exec, begin, end), KOKKOS_LAMBDA(const Index f) {
        for (Index k = 0; k < ncls; ++k) F(f, k) = 0.0;
      });
}

// Inflow patch: entering flux carries the prescribed fractions q_in; leaving flux the owner's.
template <class E>
inline void inflow_patch(const E& exec, const MeshViewsIn<MemOf<E>>& m, Index begin, Index end, const ConstScalarFieldIn<MemOf<E>>& U,
                         const ConstCellFieldIn<MemOf<E>>& q, const Kokkos::View<const Real*, Layout, MemOf<E>>& q_in,
                         const FaceFieldIn<MemOf<E>>& F) {
  const Index ncls = static_cast<Index>(q.extent(1));
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("face_flux_inflow"), Kokkos::RangePolicy<E>(exec, begin, end), KOKKOS_LAMBDA(const Index f) {
        const Real u = U(f);
        for (Index k = 0; k < ncls; ++k) F(f, k) = u * (u < 0 ? q_in(k) : q(fc(f, 0), k));
      });
}

// Outflow patch: the owner's fractions leave at the face flux (prescribed by the velocity field);
// a reversed face flux re-enters with the owner's composition (zero gradient).
template <class E>
inline void outflow_patch(const E& exec, const MeshViewsIn<MemOf<E>>& m, Index begin, Index end, const ConstScalarFieldIn<MemOf<E>>& U,
                          const ConstCellFieldIn<MemOf<E>>& q, const FaceFieldIn<MemOf<E>>& F) {
  const Index ncls = static_cast<Index>(q.extent(1));
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("face_flux_outflow"), Kokkos::RangePolicy<E>(exec, begin, end), KOKKOS_LAMBDA(const Index f) {
        const Real u = U(f);
        for (Index k = 0; k < ncls; ++k) F(f, k) = u * q(fc(f, 0), k);
      });
}

}  // namespace granflow::kernels
