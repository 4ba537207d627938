// SPDX-License-Identifier: BSD-3-Clause
// Benchmark-only variant of the cell update: fluxes scattered from faces with atomics. Its sums
// depend on thread order, so the solver never uses it; perf/ compares it with the gather.
#pragma once

#include "kernels/mesh_views.hpp"

namespace granflow::kernels {

inline void scatter_update_atomic(const ExecSpace& exec, const MeshViews& m, const ConstCellField& q_stage,
                                  const Kokkos::View<const Real**, ClassLayout, MemSpace>& F, Real dt,
                                  const CellField& div_scratch, const CellField& q_out) {
  const Index ncls = static_cast<Index>(q_stage.extent(1));
  auto fc = m.face_cells;
  auto vol = m.cell_volume;
  Kokkos::deep_copy(exec, div_scratch, 0.0);
  Kokkos::parallel_for(
      GF_LABEL("face_scatter_atomic"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_faces),
      KOKKOS_LAMBDA(const Index f) {
        const Index o = fc(f, 0), n = fc(f, 1);
        for (Index k = 0; k < ncls; ++k) {
          Kokkos::atomic_add(&div_scratch(o, k), F(f, k));
          if (n >= 0) Kokkos::atomic_add(&div_scratch(n, k), -F(f, k));
        }
      });
  Kokkos::parallel_for(
      GF_LABEL("cell_update_after_scatter"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c) {
        for (Index k = 0; k < ncls; ++k) q_out(c, k) = q_stage(c, k) - dt / vol(c) * div_scratch(c, k);
      });
}

}  // namespace granflow::kernels
