// SPDX-License-Identifier: BSD-3-Clause
// Face fluxes of the size-class fractions carried by the bulk volumetric face flux U (m^3/s,
// positive from owner to neighbour): first-order upwind or MUSCL with a TVD limiter in the
// unstructured r-factor form r = 2 grad(q_C).d_CD / (q_D - q_C) - 1 (reduces to the classic
// ratio of successive differences on uniform 1D grids). The interior face fluxes are functors
// (the face kernels here and the fused stage, kernels/fused_stage.hpp, run the same arithmetic);
// the boundary ones are one kernel over all boundary faces, so the interior never branches on
// boundary type.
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

// Most classes the fused stage (kernels/fused_stage.hpp) holds in registers; above it the stage
// takes the general path.
constexpr Index kMaxFaceClasses = 16;

// Where a face-flux functor puts the flux of class k: the face-flux array (the face kernels) or
// registers (the fused stage).
template <class M>
struct FaceArraySink {
  FaceFieldIn<M> F;
  Index f;
  KOKKOS_INLINE_FUNCTION void operator()(const Index k, const Real v) const { F(f, k) = v; }
};
struct RegisterSink {
  Real* Fk;
  KOKKOS_INLINE_FUNCTION void operator()(const Index k, const Real v) const { Fk[k] = v; }
};

// The flux of every class through interior face f, handed to `out(k, F)`: one definition of the
// arithmetic shared by the face kernels below and the fused stage, so both give the same bits.
// MUSCL fraction reconstruction; `grad` may be empty for Limiter::Upwind.
template <class M>
struct FractionFaceFlux {
  ConstFaceCellsViewIn<M> fc;
  ConstVecFieldIn<M> xc;
  ConstScalarFieldIn<M> U;
  ConstCellFieldIn<M> q;
  Kokkos::View<const Real** [3], ClassLayout, M> grad;
  Limiter lim;
  Index ncls;
  // NK > 0: the class count known at compile time (== ncls), so the loops unroll into registers.
  template <int NK, class Sink>
  KOKKOS_INLINE_FUNCTION void run(const Index f, const Sink& out) const {
    const Index nk = NK > 0 ? NK : ncls;
    const Real u = U(f);
    const auto [C, D] = upwind_cells(fc, u, f);
    for (Index k = 0; k < nk; ++k) {
      Real gd = 0;
      if (lim != Limiter::Upwind)
        for (int d = 0; d < 3; ++d) gd += grad(C, k, d) * (xc(D, d) - xc(C, d));
      out(k, u * muscl_face_value(lim, q(C, k), q(D, k), gd));
    }
  }
};

// Runs a face-flux functor over the interior faces into F (faces x classes).
// NK > 0: the class count at compile time (the functor's loops unroll).
template <int NK, class E, class Flux>
inline void interior_flux_n(const E& exec, const char* label, Index n_interior_faces, const Flux& flux,
                            const FaceFieldIn<MemOf<E>>& F) {
  Kokkos::parallel_for(
      label, Kokkos::RangePolicy<E>(exec, 0, n_interior_faces),
      KOKKOS_LAMBDA(const Index f) { flux.template run<NK>(f, FaceArraySink<MemOf<E>>{F, f}); });
}

template <class E, class Flux>
inline void interior_flux_with(const E& exec, const char* label, Index n_interior_faces, const Flux& flux,
                               const FaceFieldIn<MemOf<E>>& F) {
  with_class_count(F.extent(1), [&](auto nk) { interior_flux_n<decltype(nk)::value>(exec, label, n_interior_faces, flux, F); });
}

// First-order upwind: F = U q_C, the value FractionFaceFlux gives with Limiter::Upwind (bitwise:
// muscl_face_value returns q_C), without reading the downwind cell or the limiter.
template <class M>
struct UpwindFaceFlux {
  ConstFaceCellsViewIn<M> fc;
  ConstScalarFieldIn<M> U;
  ConstCellFieldIn<M> q;
  Index ncls;
  template <int NK, class Sink>
  KOKKOS_INLINE_FUNCTION void run(const Index f, const Sink& out) const {
    const Index nk = NK > 0 ? NK : ncls;
    const Real u = U(f);
    const Index C = upwind_cells(fc, u, f).C;
    for (Index k = 0; k < nk; ++k) out(k, u * q(C, k));
  }
};

// Fluxes already in a face array (computed once per face by interior_flux_with): what the fused
// stage reads where recomputing each face from both of its cells would cost more than the
// array's traffic (MUSCL: two divisions per face and class).
template <class M>
struct StoredFaceFlux {
  Kokkos::View<const Real**, ClassLayout, M> F;
  template <int NK, class Sink>
  KOKKOS_INLINE_FUNCTION void run(const Index f, const Sink& out) const {
    const Index nk = NK > 0 ? NK : static_cast<Index>(F.extent(1));
    for (Index k = 0; k < nk; ++k) out(k, F(f, k));
  }
};

template <class M>
UpwindFaceFlux<M> upwind_face_flux(const MeshViewsIn<M>& m, const ConstScalarFieldIn<M>& U, const ConstCellFieldIn<M>& q) {
  return UpwindFaceFlux<M>{m.face_cells, U, q, static_cast<Index>(q.extent(1))};
}

template <class M>
FractionFaceFlux<M> fraction_face_flux(const MeshViewsIn<M>& m, const ConstScalarFieldIn<M>& U, const ConstCellFieldIn<M>& q,
                                       const Kokkos::View<const Real** [3], ClassLayout, M>& grad, Limiter lim) {
  return FractionFaceFlux<M>{m.face_cells, m.cell_centroid, U, q, grad, lim, static_cast<Index>(q.extent(1))};
}

// F(f, k) = U(f) * q_face(f, k) on interior faces. `grad` may be empty for Limiter::Upwind.
template <class E>
inline void interior_flux(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstScalarFieldIn<MemOf<E>>& U,
                          const ConstCellFieldIn<MemOf<E>>& q, const Kokkos::View<const Real** [3], ClassLayout, MemOf<E>>& grad,
                          Limiter lim, const FaceFieldIn<MemOf<E>>& F) {
  interior_flux_with(exec, GF_LABEL("face_flux_interior"), m.n_interior_faces, fraction_face_flux<MemOf<E>>(m, U, q, grad, lim), F);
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

template <class M>
struct CompositionFaceFlux {
  ConstFaceCellsViewIn<M> fc;
  ConstVecFieldIn<M> xc;
  ConstScalarFieldIn<M> U;
  ConstCellFieldIn<M> q;
  ConstCellFieldIn<M> c;
  Kokkos::View<const Real** [3], ClassLayout, M> grad;
  Limiter lim;
  ConstScalarFieldIn<M> theta;
  Real share, phi_min;
  Index ncls;
  // NK > 0: the class count known at compile time (== ncls), so the loops unroll into registers.
  template <int NK, class Sink>
  KOKKOS_INLINE_FUNCTION void run(const Index f, const Sink& out) const {
    const Index nk = NK > 0 ? NK : ncls;
    const Real u = U(f);
    const auto [C, D] = upwind_cells(fc, u, f);
    Real phiC = 0, phiD = 0;
    for (Index k = 0; k < nk; ++k) {
      phiC += q(C, k);
      phiD += q(D, k);
    }
    Real ch[NK > 0 ? NK : kMaxFaceClasses];
    Real sum = 0;
    const bool recon = u != 0.0 && phiC > phi_min && phiD > phi_min && nk <= kMaxFaceClasses;
    if (recon)
      for (Index k = 0; k < nk; ++k) {
        Real gd = 0;
        for (int d = 0; d < 3; ++d) gd += grad(C, k, d) * (xc(D, d) - xc(C, d));
        ch[k] = muscl_face_value(lim, c(C, k), c(D, k), gd);
        sum += ch[k];
      }
    if (!recon || !(sum > 0)) {
      for (Index k = 0; k < nk; ++k) out(k, u * q(C, k));
      return;
    }
    // The blend: c_C + lambda (ch - c_C) <= c_C share / theta_C for every class.
    const Real th = theta(C);
    Real lambda = 1.0;
    for (Index k = 0; k < nk; ++k) {
      ch[k] /= sum;
      const Real cc = c(C, k), up = ch[k] - cc;
      if (up <= 0) continue;
      const Real room = th > 0 ? cc * (share / th - 1.0) : up;
      lambda = math::min(lambda, room > 0 ? room / up : 0.0);
    }
    for (Index k = 0; k < nk; ++k) out(k, u * phiC * (c(C, k) + lambda * (ch[k] - c(C, k))));
  }
};

template <class M>
CompositionFaceFlux<M> composition_face_flux(const MeshViewsIn<M>& m, const ConstScalarFieldIn<M>& U, const ConstCellFieldIn<M>& q,
                                             const ConstCellFieldIn<M>& c, const Kokkos::View<const Real** [3], ClassLayout, M>& grad,
                                             Limiter lim, const ConstScalarFieldIn<M>& theta, Real share, Real phi_min) {
  return CompositionFaceFlux<M>{m.face_cells, m.cell_centroid, U, q, c, grad, lim, theta, share, phi_min,
                                static_cast<Index>(q.extent(1))};
}

// What a boundary patch does to the class fluxes (walls and symmetry planes: Zero).
enum class BoundaryFlux : int { Zero = 0, Inflow = 1, Outflow = 2 };

// Every boundary patch in one launch: patch_of(f - n_interior_faces) is the patch of boundary face
// f (-1: none, the face is left alone), kind(p) its BoundaryFlux as an int and q_in(p, k) an
// inflow patch's fractions. Walls and symmetry planes pass nothing; an inflow patch lets the
// prescribed fractions in where the flux enters and the owner's out where it leaves; an outflow
// patch passes the owner's fractions at the face flux either way (a reversed flux re-enters with
// the owner's composition: zero gradient).
template <class E>
inline void boundary_flux(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstIndexViewIn<MemOf<E>>& patch_of,
                          const Kokkos::View<const int*, Layout, MemOf<E>>& kind,
                          const Kokkos::View<const Real**, ClassLayout, MemOf<E>>& q_in, const ConstScalarFieldIn<MemOf<E>>& U,
                          const ConstCellFieldIn<MemOf<E>>& q, const FaceFieldIn<MemOf<E>>& F) {
  const Index ncls = static_cast<Index>(q.extent(1));
  const Index nif = m.n_interior_faces;
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("face_flux_boundary"), Kokkos::RangePolicy<E>(exec, nif, m.n_faces), KOKKOS_LAMBDA(const Index f) {
        const Index p = patch_of(f - nif);
        if (p < 0) return;
        const int kd = kind(p);
        const Real u = U(f);
        for (Index k = 0; k < ncls; ++k) {
          if (kd == static_cast<int>(BoundaryFlux::Inflow))
            F(f, k) = u * (u < 0 ? q_in(p, k) : q(fc(f, 0), k));
          else if (kd == static_cast<int>(BoundaryFlux::Outflow))
            F(f, k) = u * q(fc(f, 0), k);
          else
            F(f, k) = 0.0;
        }
      });
}

}  // namespace granflow::kernels
