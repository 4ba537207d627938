// SPDX-License-Identifier: BSD-3-Clause
// One bin time step (kinematic bulk flow: surface, channel and budgets + segregation drift + transport)
// on the paper wedge at three mesh sizes: cells/s and the scaling with cell count. `--tiny` runs
// small meshes for a few steps (ctest). The ratio printed is cells/s against a plain copy of the
// fraction field (the memory-bandwidth floor measured in the same run). `--cylinder N_CORE N_RING
// NZ [STEPS]` runs one full 3D O-grid bin of that size instead (and prints its mesh build time);
// `--kernels` adds the time and launches of each kernel per step. Launches per step are counted
// through the Kokkos Tools callbacks (perf/bench_common.hpp).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "bench_common.hpp"
#include "core/bin_mesh.hpp"
#include "models/bulk_flow/kinematic.hpp"
#include "models/segregation/segregation.hpp"
#include "models/transport/transport.hpp"

using namespace granflow;

namespace {
bool g_kernel_times = false;  // --kernels: the time of each kernel of the step

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

void bench_mesh(const Mesh& m, Real sector, int steps);

void bench(Index nr, Index nz, int steps) {
  WedgeBinSpec w;
  w.nr = nr;
  w.nz = nz;
  const Mesh m = build_mesh(renumber_rcm(wedge_bin_source(w)));
  bench_mesh(m, std::sin(5.0 * M_PI / 180) / (2 * M_PI), steps);
}

// The full 3D O-grid bin (cases/bin3d.yaml, cases/hopper3d_large.yaml), with the mesh build time.
void bench_cylinder(Index n_core, Index n_ring, Index nz, int steps) {
  CylinderBinSpec c;
  c.n_core = n_core;
  c.n_ring = n_ring;
  c.nz = nz;
  const double t0 = now();
  const Mesh m = build_mesh(renumber_rcm(cylinder_bin_source(c)));
  Kokkos::fence();  // mesh Views filled before reading the clock
  std::printf("cylinder bin mesh: %d cells built in %.2f s\n", m.n_owned, now() - t0);
  bench_mesh(m, m.total_volume() / (M_PI * 0.275 * 0.275 * 0.77), steps);
}

void bench_mesh(const Mesh& m, Real sector, int steps) {
  const Real phi = 0.64 * (1 - 1e-3);
  // The shipped bin cases' physics: the 2-diameter shear band (fill-mean diameter 3.9 mm) and
  // MUSCL with composition reconstruction, forward Euler.
  KinematicOptions ko;
  ko.B0_m = 0.009;
  ko.band_sigma_m = 2.0 * 3.9e-3;
  KinematicFlow flow(m, ko, phi, 2.8e-3, sector);
  Segregation seg(m, {2.6e-3, 5.2e-3}, SegregationOptions{});
  TransportOptions to;
  to.limiter = kernels::Limiter::VanLeer;
  to.composition = true;
  to.composition_share = 0.7;
  to.rk_order = 1;
  std::vector<PatchBC> bcs(m.patches.size());
  bcs[m.find_patch("orifice") - m.patches.data()].kind = BCKind::Outflow;
  Transport tr(m, 2, to, bcs, true);
  CellField q("q", m.n_local, 2);
  Kokkos::deep_copy(q, 0.5 * phi);
  CellField copy("copy", m.n_local, 2);
  auto one_step = [&] {
    flow.update(q);
    seg.set_shear_rate(flow.shear_rate());
    const Real dt = std::min(0.5 / flow.bulk_rate(), seg.stable_dt(q, 0.25));
    flow.build_step_flux(dt, 0.7);
    tr.step(q, flow.transport_flux(), dt, seg.hook());
  };
  const auto launches = perf::launches_of(one_step);
  Kokkos::fence();  // start the clock on an idle device
  const double t0 = now();
  for (int s = 0; s < steps; ++s) one_step();
  Kokkos::fence();  // all steps done before reading the clock
  const double t1 = now();
  if (g_kernel_times) {
    perf::KernelTimer timer;
    for (int s = 0; s < steps; ++s) one_step();
    Kokkos::fence();  // the last kernel ended
    timer.print("the bin step", steps);
  }
  for (int s = 0; s < 20; ++s) Kokkos::deep_copy(copy, q);
  Kokkos::fence();  // copies done
  const double t2 = now();
  const double rate = double(m.n_owned) * steps / (t1 - t0);
  const double copy_rate = double(m.n_owned) * 20 / (t2 - t1);
  std::printf(
      "bin step: %7d cells  %8.3f ms/step  %10.4g cells/s  (%.3g of a field copy; %d shear-band sweeps; %ld kernel launches "
      "+ %ld deep copies per step)\n",
      m.n_owned, 1e3 * (t1 - t0) / steps, rate, rate / copy_rate, flow.stats().band_sweeps, launches.first, launches.second);
}
}  // namespace

int main(int argc, char** argv) {
  Kokkos::initialize(argc, argv);
  {
    const bool tiny = argc > 1 && std::strcmp(argv[1], "--tiny") == 0;
    g_kernel_times = perf::has_flag(argc, argv, "--kernels");
    if (argc > 1 && std::strcmp(argv[1], "--cylinder") == 0) {
      // --cylinder N_CORE N_RING NZ [STEPS]: one 3D O-grid of that size (2,022,400 cells: 32 64 200).
      if (argc < 5) {
        std::fprintf(stderr, "usage: bench_bin_step [--tiny | --cylinder N_CORE N_RING NZ [STEPS]]\n");
        Kokkos::finalize();
        return 2;
      }
      const int steps = argc > 5 ? std::atoi(argv[5]) : 5;
      const int nc = std::atoi(argv[2]), nr = std::atoi(argv[3]), nz = std::atoi(argv[4]);
      if (nc < 2 || nr < 1 || nz < 1 || steps < 1) {
        std::fprintf(stderr, "bench_bin_step --cylinder: need N_CORE >= 2, N_RING >= 1, NZ >= 1, STEPS >= 1\n");
        Kokkos::finalize();
        return 2;
      }
      bench_cylinder(nc, nr, nz, steps);
    } else if (tiny) {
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
