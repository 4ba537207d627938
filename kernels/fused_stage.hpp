// SPDX-License-Identifier: BSD-3-Clause
// One SSP-RK stage of the fraction transport in a single pass over the cells, for the common case
// in which the bound-preserving limiter (kernels/flux_limiter.hpp) has nothing to limit.
//
// Per owned cell c, over its faces in CSR order: the interior face fluxes come from a face-flux
// functor (kernels/face_flux.hpp: upwind ones computed on the fly, each interior face from both of
// its cells with the same arithmetic, so both see the same bits; MUSCL ones read from the face
// array they were computed into, StoredFaceFlux), the boundary ones from F (written by
// kernels::boundary_flux), and in the same loop the cell accumulates
//  - the flux divergence of the gather (kernels::gather_update),
//  - what each class sends out through bulk and exchange fluxes (kernels::positivity_factors),
//  - what the bulk fluxes bring in and take out (the first sweep of kernels::packing_sweep).
// It then writes the stage update and counts the cells where positivity would give some beta < 1
// or packing some alpha < 1. Every sum runs over the same terms in the same order as in those
// kernels, so when the count is 0 (summed over ranks) the written stage is bitwise the one of the
// general path; otherwise the caller discards it and runs the general path (materialised face
// fluxes, limiter factors, gather), which is why q_out must not alias q_base or q_in.
//
// Memory traffic per stage (the byte model in perf/README.md): q_in and q_base read once, q_out
// written once, U, face_cells, the CSR offsets and faces and the cell volumes read once (the
// face signs come from face_cells); with upwind fluxes no face-sized class array is written or
// read except on the boundary faces.
#pragma once

#include "kernels/face_flux.hpp"
#include "kernels/flux_limiter.hpp"

namespace granflow::kernels {

// NK > 0: the class count at compile time (the loops unroll and the per-class sums stay in
// registers); NK = 0: any count up to kMaxFaceClasses. HasG: an exchange flux G is given.
template <int NK, bool HasG, class E, class Flux>
inline Index fused_stage_n(const E& exec, const MeshViewsIn<MemOf<E>>& m, const Flux& flux, const ConstScalarFieldIn<MemOf<E>>& U,
                           const Kokkos::View<const Real**, ClassLayout, MemOf<E>>& F_boundary,
                           const Kokkos::View<const Real**, ClassLayout, MemOf<E>>& G, const ConstCellFieldIn<MemOf<E>>& q_base,
                           const ConstCellFieldIn<MemOf<E>>& q_in, Real dt, Real a, Real b_coef, Real phi_max,
                           const CellFieldIn<MemOf<E>>& q_out) {
  constexpr int kN = NK > 0 ? NK : static_cast<int>(kMaxFaceClasses);
  const Index ncls = NK > 0 ? NK : static_cast<Index>(q_in.extent(1));
  constexpr bool has_g = HasG;
  const Index nif = m.n_interior_faces;
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto fc = m.face_cells;
  auto vol = m.cell_volume;
  Index limited = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("transport_fused_stage"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c, Index& n_limited) {
        const Real s = dt / vol(c);
        Real div[kN], out_bulk[kN], out_ex[kN];
        for (Index k = 0; k < ncls; ++k) div[k] = out_bulk[k] = out_ex[k] = 0;
        Real in = 0, out = 0;
        for (Index j = off(c); j < off(c + 1); ++j) {
          const Index f = cf(j);
          const Real sj = fc(f, 0) == c ? 1.0 : -1.0;  // cell_face_sign, from the face's cells it reads anyway
          Real Fk[kN];
          if (f < nif)
            flux.template run<NK>(f, RegisterSink{Fk});
          else
            for (Index k = 0; k < ncls; ++k) Fk[k] = F_boundary(f, k);
          // The packing sweep's donor/receiver split (face_ends). A face with U = 0 has F = 0, so
          // where its terms go changes no sum (all of them are sums of non-negative terms).
          const bool donor = face_ends(fc, U, f).donor == c;
          const bool leaving = sj * U(f) > 0;  // positivity_factors' test (differs from donor only at U = 0)
          for (Index k = 0; k < ncls; ++k) div[k] += sj * (has_g ? Fk[k] + G(f, k) : Fk[k]);
          if (has_g)
            for (Index k = 0; k < ncls; ++k) out_ex[k] += math::max(sj * G(f, k), 0.0);
          if (donor) {
            for (Index k = 0; k < ncls; ++k) {
              const Real af = math::fabs(Fk[k]);
              if (leaving) out_bulk[k] += af;
              out += af;
            }
          } else {
            for (Index k = 0; k < ncls; ++k) in += math::fabs(Fk[k]);
          }
        }
        // Would the limiter act here? (positivity_factors' beta, packing_sweep's first alpha)
        bool lim = false;
        Real phi = 0;
        for (Index k = 0; k < ncls; ++k) {
          const Real avail = q_in(c, k) * vol(c) / dt - out_ex[k];
          const Real bk = (out_bulk[k] > 0 && out_bulk[k] > avail) ? math::max(avail, 0.0) / out_bulk[k] : 1.0;
          if (bk < 1.0) lim = true;
          phi += q_in(c, k);
        }
        const Real space = (phi_max - phi) * vol(c) / dt + out;
        Real al = in > space ? math::max(space, 0.0) / in : 1.0;
        al = math::min(al, 1.0);
        if (1.0 - al > 0) lim = true;
        if (lim) ++n_limited;
        for (Index k = 0; k < ncls; ++k) {
          const Real euler = q_in(c, k) - s * div[k];
          q_out(c, k) = a == 0.0 ? b_coef * euler : a * q_base(c, k) + b_coef * euler;
        }
      },
      limited);
  return limited;
}

// Returns the number of owned cells where the limiter would act (0: q_out holds the stage).
// Needs at most kMaxFaceClasses classes.
template <class E, class Flux>
inline Index fused_stage(const E& exec, const MeshViewsIn<MemOf<E>>& m, const Flux& flux, const ConstScalarFieldIn<MemOf<E>>& U,
                         const Kokkos::View<const Real**, ClassLayout, MemOf<E>>& F_boundary,
                         const Kokkos::View<const Real**, ClassLayout, MemOf<E>>& G, const ConstCellFieldIn<MemOf<E>>& q_base,
                         const ConstCellFieldIn<MemOf<E>>& q_in, Real dt, Real a, Real b_coef, Real phi_max,
                         const CellFieldIn<MemOf<E>>& q_out) {
  Index n_limited = 0;
  with_class_count(q_in.extent(1), [&](auto nk) {
    constexpr int N = decltype(nk)::value;
    n_limited = G.extent(0) > 0
                    ? fused_stage_n<N, true>(exec, m, flux, U, F_boundary, G, q_base, q_in, dt, a, b_coef, phi_max, q_out)
                    : fused_stage_n<N, false>(exec, m, flux, U, F_boundary, G, q_base, q_in, dt, a, b_coef, phi_max, q_out);
  });
  return n_limited;
}

}  // namespace granflow::kernels
