// SPDX-License-Identifier: BSD-3-Clause
// Benchmark-only: the least work a bounded upwind stage can do per cell, the gather of
// U q_upwind over the cell's faces and the Euler update, with no bound test and no boundary
// fluxes (boundary faces are skipped). It moves the same bytes as kernels::fused_stage (the
// byte model of perf/README.md), so its rate is the ceiling of the fused pass on this machine:
// what the access pattern allows, whatever the bounds logic costs.
#pragma once

#include "kernels/mesh_views.hpp"

namespace granflow::kernels {

template <int NK>
inline void gather_bound_n(const ExecSpace& exec, const MeshViews& m, const ConstScalarField& U, const ConstCellField& q, Real dt,
                           const CellField& q_out) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto fc = m.face_cells;
  auto vol = m.cell_volume;
  const Index nif = m.n_interior_faces;
  Kokkos::parallel_for(
      GF_LABEL("bench_gather_bound"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_owned), KOKKOS_LAMBDA(const Index c) {
        Real div[NK] = {};
        for (Index j = off(c); j < off(c + 1); ++j) {
          const Index f = cf(j);
          if (f >= nif) continue;
          const Index a = fc(f, 0);
          const Real u = U(f);
          const Real sj = a == c ? u : -u;
          const Index C = u >= 0 ? a : fc(f, 1);
          for (int k = 0; k < NK; ++k) div[k] += sj * q(C, k);
        }
        const Real s = dt / vol(c);
        for (int k = 0; k < NK; ++k) q_out(c, k) = q(c, k) - s * div[k];
      });
}

}  // namespace granflow::kernels
