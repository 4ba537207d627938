// SPDX-License-Identifier: BSD-3-Clause
// One step of the incompressible projection solver (src/models/incompressible/) on the lid-driven
// cavity at Re = 100, at three mesh sizes (32², 64², 128²; `--tiny`: 8² and 16² for a few steps,
// ctest): time per step, cell-steps/s, CG iterations per step (pressure, the three velocity
// components), and the bandwidth of the Jacobi-CG iterations against the STREAM triad measured in
// the same run (`--team`: every mesh on ExecSpace, not on SmallExecSpace below
// IncompressibleOptions::serial_below_cells). Byte model of one Jacobi-CG iteration per matrix row (Kokkos Kernels spmv and
// BLAS-1, implicit_diffusion.cpp): spmv 4 (row offset) + nnz/row x (4 column + 8 value) + 8 (x,
// gathered, counted once) + 8 (y); dot 16; two axpby 48; nrm2 8; mult 24; dot 16; axpby 24.
// The step's other kernels (gradients, fluxes, right-hand sides) are not in the model, so the
// printed ratio is a lower bound of the step's use of the memory system.
// `--mu-i`: the accurate level's step instead, a granular column (glass beads, the mu(I)
// rheology with its viscosity iterated in the step) collapsing under air in a box (two phases,
// volume of fluid), at 32², 64² and 128² after 40 steps of the collapse: the same figures plus the
// Picard iterations per step (each one three velocity solves) and the steps whose iterations ran
// out, each size three times: plain Picard with full inner solves (`plain`, the iterations before
// 2026-12-22's third session), the default Anderson-accelerated, inexact iterations (`anderson`),
// and those with the consistent scheme (`consistent`: mu_i.pressure_coupling momentum and
// transpose_stabilisation 1, cases/README.md's silo convergence study).
#include <chrono>
#include <cstdio>
#include <cstring>
#include <typeinfo>
#include <vector>

#include "bench_common.hpp"
#include "core/generators.hpp"
#include "core/mesh.hpp"
#include "models/incompressible/incompressible_flow.hpp"

using namespace granflow;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

bool g_team = false;  // --team: step every mesh on ExecSpace (no Serial path for small meshes)

void bench(Index n, int warm, int steps, double triad) {
  BoxSpec b;
  b.n = {n, n, 1};
  b.hi = {1.0, 1.0, 1.0 / n};
  const Mesh m = build_mesh(renumber_rcm(box_source(b)));
  std::vector<FlowPatch> patches;
  for (const Patch& p : m.patches) {
    FlowPatch fp;
    if (p.name == "ymax") fp.velocity = {1.0, 0.0, 0.0};
    if (p.name == "zmin" || p.name == "zmax") fp.kind = FlowPatch::Kind::Symmetry;
    patches.push_back(fp);
  }
  IncompressibleOptions o;
  o.nu = 0.01;
  if (g_team) o.serial_below_cells = 0;
  IncompressibleFlow flow(m, o, patches);
  for (int s = 0; s < warm; ++s) flow.step(flow.stable_dt());  // a developed flow: its iteration counts
  long it_p = 0, it_m = 0;
  Kokkos::fence();
  const double t0 = now();
  for (int s = 0; s < steps; ++s) {
    const FlowStepStats st = flow.step(flow.stable_dt());
    it_p += st.cg_pressure;
    it_m += st.cg_momentum_total;
  }
  Kokkos::fence();
  const double t = (now() - t0) / steps;
  const double nnz_row = static_cast<double>(flow.pressure_nnz()) / flow.pressure_rows();
  const double bytes_iter = 4 + nnz_row * 12 + 8 + 8 + 16 + 48 + 8 + 24 + 16 + 24;  // per row
  const double rows_iter = static_cast<double>(it_p + it_m) / steps * m.n_owned;  // per step
  const double gbs = bytes_iter * rows_iter / t / 1e9;
  std::printf("%4d^2 %8d cells %-6s  %8.2f ms/step  %7.3f Mcell-steps/s  CG/step: pressure %6.1f, velocity %5.1f  "
              "%6.1f B/row-iter  CG bytes %6.2f GB/s = %.2f of STREAM\n",
              n, m.n_owned, flow.on_small_space() ? "small" : "team", 1e3 * t, m.n_owned / t / 1e6, static_cast<double>(it_p) / steps,
              static_cast<double>(it_m) / steps, bytes_iter, gbs, gbs * 1e9 / triad);
}

// The collapse of a granular column (a quarter of the box wide, half of it high) under air.
enum class MuIVariant { Plain, Anderson, Consistent };

void bench_mu_i(Index n, int warm, int steps, double triad, MuIVariant variant) {
  const bool plain = variant == MuIVariant::Plain;
  BoxSpec b;
  b.n = {n, n, 1};
  const double L = 0.2;  // [m]
  b.hi = {L, L, L / n};
  const Mesh m = build_mesh(renumber_rcm(box_source(b)));
  std::vector<FlowPatch> patches;
  IncompressibleOptions o;
  for (std::size_t i = 0; i < m.patches.size(); ++i) {
    const Patch& p = m.patches[i];
    FlowPatch fp;
    if (p.name == "zmin" || p.name == "zmax") fp.kind = FlowPatch::Kind::Symmetry;
    if (p.name == "ymax") o.pressure_reference_patch = static_cast<int>(i);  // the air at the top
    patches.push_back(fp);
  }
  o.gravity = {0.0, -9.81, 0.0};
  o.cfl = 0.5;
  o.convection = kernels::Convection::Tvd;
  o.phases.on = true;
  o.phases.rho_heavy = 1500;  // glass beads (2500 kg/m^3) at a solid fraction of 0.6
  o.phases.rho_light = 1.2;
  o.phases.mu_light = 1.8e-5;
  o.mu_i.on = true;
  o.mu_i.q.diameter = 0.5e-3;
  o.mu_i.q.pressure_to_solid = 0.6 / 1500;
  o.mu_i.q.eta_max = 1e3;  // [Pa s]
  if (plain) {
    o.mu_i.anderson_depth = 0;
    o.mu_i.inner_tolerance = 0;
  }
  if (variant == MuIVariant::Consistent) {
    o.mu_i.momentum_coupling = true;
    o.mu_i.transpose_stabilisation = 1;
  }
  if (g_team) o.serial_below_cells = 0;
  IncompressibleFlow flow(m, o, patches);
  {
    auto a = Kokkos::create_mirror_view(flow.alpha());
    for (Index c = 0; c < m.n_owned; ++c)
      a(c) = m.cell_centroid_host(c, 0) < 0.25 * L && m.cell_centroid_host(c, 1) < 0.5 * L ? 1.0 : 0.0;
    Kokkos::deep_copy(flow.alpha(), a);
  }
  for (int s = 0; s < warm; ++s) flow.step(flow.stable_dt());
  long it_p = 0, it_m = 0, picard = 0, unconverged = 0;
  Kokkos::fence();
  const double t0 = now();
  for (int s = 0; s < steps; ++s) {
    const FlowStepStats st = flow.step(flow.stable_dt());
    it_p += st.cg_pressure;
    it_m += st.cg_momentum_total;
    picard += st.picard_iterations;
    unconverged += st.picard_converged ? 0 : 1;
  }
  Kokkos::fence();
  const double t = (now() - t0) / steps;
  const double nnz_row = static_cast<double>(flow.pressure_nnz()) / flow.pressure_rows();
  const double bytes_iter = 4 + nnz_row * 12 + 8 + 8 + 16 + 48 + 8 + 24 + 16 + 24;
  const double gbs = bytes_iter * static_cast<double>(it_p + it_m) / steps * m.n_owned / t / 1e9;
  const char* name = plain ? "plain" : (variant == MuIVariant::Anderson ? "anderson" : "consistent");
  std::printf("mu(I) %-10s %4d^2 %8d cells %-6s  %8.2f ms/step  %7.3f Mcell-steps/s  CG/step: pressure %6.1f, velocity %7.1f  "
              "Picard/step %5.1f (ran out in %ld of %d)  CG bytes %6.2f GB/s = %.2f of STREAM\n",
              name, n, m.n_owned, flow.on_small_space() ? "small" : "team", 1e3 * t, m.n_owned / t / 1e6,
              static_cast<double>(it_p) / steps, static_cast<double>(it_m) / steps, static_cast<double>(picard) / steps,
              unconverged, steps, gbs, gbs * 1e9 / triad);
}

}  // namespace

int main(int argc, char** argv) {
  const bool tiny = perf::has_flag(argc, argv, "--tiny");
  g_team = perf::has_flag(argc, argv, "--team");
  Kokkos::initialize(argc, argv);
  {
    const double triad = perf::stream_triad_bandwidth(tiny ? 1 << 20 : 1 << 24, tiny ? 3 : 10);
    std::printf("bench_incompressible: Kokkos %s, %d threads, STREAM triad %.2f GB/s\n", typeid(ExecSpace).name(),
                ExecSpace().concurrency(), triad / 1e9);
    const bool mu_i = perf::has_flag(argc, argv, "--mu-i");
    if (tiny) {
      bench(8, 5, 3, triad);
      bench(16, 5, 3, triad);
      bench_mu_i(8, 3, 2, triad, MuIVariant::Anderson);
      bench_mu_i(8, 3, 2, triad, MuIVariant::Consistent);
    } else if (mu_i) {
      for (Index n : {32, 64, 128})
        for (const MuIVariant v : {MuIVariant::Plain, MuIVariant::Anderson, MuIVariant::Consistent})
          bench_mu_i(n, 40, 10, triad, v);
    } else {
      for (Index n : {32, 64, 128}) bench(n, 200, 20, triad);
    }
  }
  Kokkos::finalize();
  return 0;
}
