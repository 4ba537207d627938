// One bin time step (kinematic bulk flow: surface, channel and budgets + segregation drift + transport)
// on the paper wedge at three mesh sizes: cells/s and the scaling with cell count. `--tiny` runs
// small meshes for a few steps (ctest). The ratio printed is cells/s against a plain copy of the
// fraction field (the memory-bandwidth floor measured in the same run).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "core/bin_mesh.hpp"
#include "models/bulk_flow/kinematic.hpp"
#include "models/segregation/segregation.hpp"
#include "models/transport/transport.hpp"

using namespace granflow;

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

void bench(Index nr, Index nz, int steps) {
  WedgeBinSpec w;
  w.nr = nr;
  w.nz = nz;
  Mesh m = build_mesh(renumber_rcm(wedge_bin_source(w)));
  const Real phi = 0.64 * (1 - 1e-3), sector = std::sin(5.0 * M_PI / 180) / (2 * M_PI);
  KinematicOptions ko;
  ko.B0_m = 0.009;
  KinematicFlow flow(m, ko, phi, 2.8e-3, sector);
  Segregation seg(m, {2.6e-3, 5.2e-3}, SegregationOptions{});
  TransportOptions to;
  to.limiter = kernels::Limiter::Upwind;
  to.rk_order = 1;
  std::vector<PatchBC> bcs(m.patches.size());
  bcs[m.find_patch("orifice") - m.patches.data()].kind = BCKind::Outflow;
  Transport tr(m, 2, to, bcs, true);
  CellField q("q", m.n_local, 2);
  Kokkos::deep_copy(q, 0.5 * phi);
  CellField copy("copy", m.n_local, 2);
  Kokkos::fence();  // start the clock on an idle device
  const double t0 = now();
  for (int s = 0; s < steps; ++s) {
    flow.update(q);
    seg.set_shear_rate(flow.shear_rate());
    const Real dt = std::min(0.5 / flow.bulk_rate(), seg.stable_dt(q, 0.25));
    flow.build_step_flux(dt, 0.7);
    tr.step(q, flow.transport_flux(), dt, seg.hook());
  }
  Kokkos::fence();  // all steps done before reading the clock
  const double t1 = now();
  for (int s = 0; s < 20; ++s) Kokkos::deep_copy(copy, q);
  Kokkos::fence();  // copies done
  const double t2 = now();
  const double rate = double(m.n_owned) * steps / (t1 - t0);
  const double copy_rate = double(m.n_owned) * 20 / (t2 - t1);
  std::printf("bin step: %7d cells  %8.3f ms/step  %10.4g cells/s  (%.3g of a field copy)\n", m.n_owned,
              1e3 * (t1 - t0) / steps, rate, rate / copy_rate);
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::initialize(argc, argv);
  {
    const bool tiny = argc > 1 && std::strcmp(argv[1], "--tiny") == 0;
    if (tiny) {
      bench(8, 20, 3);
      bench(16, 40, 3);
      bench(22, 60, 3);
    } else {
      bench(22, 60, 40);
      bench(44, 120, 40);
      bench(88, 240, 20);
    }
  }
  Kokkos::finalize();
  return 0;
}
