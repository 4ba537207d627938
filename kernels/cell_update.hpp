// SPDX-License-Identifier: BSD-3-Clause
// Cell update by deterministic gather through the CSR cell->face map: each cell sums its own
// faces' fluxes in a fixed order, so results are bitwise reproducible and need no atomics.
#pragma once

#include "kernels/mesh_views.hpp"

namespace granflow::kernels {

// Max over owned cells of outflow / volume [1/s] for face volume fluxes U: the CFL rate behind
// Transport::stable_dt, also the advect scene's cost estimate before a run. A max is exact, so the
// result does not depend on the reduction order.
template <class E>
inline Real max_outflow_rate(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstScalarFieldIn<MemOf<E>>& U) {
  Real rate = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("transport_stable_dt"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c, Real& r) {
        const Real x = cell_outflow(m, U, c) / m.cell_volume(c);
        if (x > r) r = x;
      },
      Kokkos::Max<Real>(rate));
  return rate;
}

// Classes accumulated together per pass over a cell's faces.
constexpr Index kGatherBlock = 8;

// q_out = a * q_base + b * (q_stage - dt/V * sum_faces sign * (F + G))   (one SSP-RK stage)
template <class E>
inline void gather_update(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstCellFieldIn<MemOf<E>>& q_base,
                          const ConstCellFieldIn<MemOf<E>>& q_stage, const Kokkos::View<const Real**, ClassLayout, MemOf<E>>& F,
                          const Kokkos::View<const Real**, ClassLayout, MemOf<E>>& G, Real dt, Real a, Real b_coef,
                          const CellFieldIn<MemOf<E>>& q_out) {
  const Index ncls = static_cast<Index>(q_stage.extent(1));
  const bool has_g = G.extent(0) > 0;
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  auto vol = m.cell_volume;
  Kokkos::parallel_for(
      GF_LABEL("cell_gather_update"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c) {
        const Real s = dt / vol(c);
        // Classes in blocks of kBlock held in registers, so the CSR map is read once per block
        // (not once per class); the face order per class stays fixed, so sums are reproducible.
        for (Index k0 = 0; k0 < ncls; k0 += kGatherBlock) {
          const Index nb = ncls - k0 < kGatherBlock ? ncls - k0 : kGatherBlock;
          Real div[kGatherBlock] = {};
          for (Index j = off(c); j < off(c + 1); ++j) {
            const Index f = cf(j);
            const Real sj = sg(j);
            for (Index b = 0; b < nb; ++b) div[b] += sj * (has_g ? F(f, k0 + b) + G(f, k0 + b) : F(f, k0 + b));
          }
          for (Index b = 0; b < nb; ++b) {
            const Index k = k0 + b;
            const Real euler = q_stage(c, k) - s * div[b];
            q_out(c, k) = a == 0.0 ? b_coef * euler : a * q_base(c, k) + b_coef * euler;
          }
        }
      });
}

}  // namespace granflow::kernels
