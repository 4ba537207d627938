// SPDX-License-Identifier: BSD-3-Clause
// Transport-step benchmark on a 3D hex box (>= 1M cells, 5 classes by default): cell updates/s,
// effective bytes/s (each View read or written counted once per step) and the ratio to the STREAM
// triad bandwidth measured in the same run; the minimal flux+gather pair, the full bounded step
// (upwind/Euler and MUSCL/SSP-RK2), the atomic-scatter variant, and cell orderings (natural,
// RCM, random shuffle standing in for an unordered imported mesh).
#include <algorithm>
#include <cstdio>
#include <numeric>
#include <random>

#include "atomic_scatter.hpp"
#include "bench_common.hpp"
#include "core/generators.hpp"
#include "kernels/cell_update.hpp"
#include "kernels/face_flux.hpp"
#include "models/transport/transport.hpp"

using namespace granflow;

namespace {

MeshSource shuffled(const MeshSource& s, unsigned seed) {
  std::vector<Index> order(s.n_cells());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(seed));
  MeshSource o = s;
  o.shapes.clear();
  o.cell_nodes.clear();
  o.cell_node_offsets.assign(1, 0);
  for (Index c : order) {
    o.shapes.push_back(s.shapes[c]);
    for (Index k = s.cell_node_offsets[c]; k < s.cell_node_offsets[c + 1]; ++k) o.cell_nodes.push_back(s.cell_nodes[k]);
    o.cell_node_offsets.push_back(static_cast<Index>(o.cell_nodes.size()));
  }
  return o;
}

struct Result {
  double step_s, flux_gather_s, atomic_s;
  double bytes_step, bytes_fg;
  int sweeps;
};

Result measure(const Mesh& m, int nk, kernels::Limiter lim, int rk, int reps) {
  TransportOptions o;
  o.limiter = lim;
  o.rk_order = rk;
  o.cfl = 0.5;
  // Uniform flow through the box: inflow on the min faces, outflow on the max faces, so the field is
  // divergence-free and the packing limiter's first sweep already finds nothing to limit (as in
  // full material); a compressing field would pile material against walls and iterate.
  std::vector<PatchBC> bcs(m.patches.size());
  for (std::size_t p = 0; p < m.patches.size(); ++p) {
    const std::string& name = m.patches[p].name;
    if (name.find("min") != std::string::npos) bcs[p] = PatchBC{BCKind::Inflow, std::vector<Real>(nk, 0.1)};
    if (name.find("max") != std::string::npos) bcs[p] = PatchBC{BCKind::Outflow, {}};
  }
  Transport tr(m, nk, o, bcs, false);
  CellField q(GF_LABEL("bench_q"), m.n_local, nk);
  Kokkos::deep_copy(q, 0.1);
  ScalarField U(GF_LABEL("bench_U"), m.n_faces);
  {
    auto n = m.face_normal;
    auto a = m.face_area;
    Kokkos::parallel_for(
        GF_LABEL("bench_velocity"), CellPolicy(0, m.n_faces),
        KOKKOS_LAMBDA(const Index f) { U(f) = a(f) * (1.0 * n(f, 0) + 0.5 * n(f, 1) + 0.25 * n(f, 2)); });
  }
  const Real dt = tr.stable_dt(U);
  Result r{};
  r.step_s = perf::time_best(reps, [&] { tr.step(q, U, dt); });
  r.sweeps = tr.last_limiter_sweeps();
  // Minimal pair: face flux + gather (one Euler stage without limiting).
  const MeshViews mv = m.views();
  FaceField F(GF_LABEL("bench_F"), m.n_faces, nk);
  CellField out(GF_LABEL("bench_out"), m.n_local, nk), scratch(GF_LABEL("bench_scratch"), m.n_local, nk);
  r.flux_gather_s = perf::time_best(reps, [&] {
    kernels::interior_flux(ExecSpace(), mv, U, q, GradField(), kernels::Limiter::Upwind, F);
    kernels::gather_update(ExecSpace(), mv, q, q, F, FaceField(), dt, 0.0, 1.0, out);
  });
  r.atomic_s = perf::time_best(reps, [&] {
    kernels::interior_flux(ExecSpace(), mv, U, q, GradField(), kernels::Limiter::Upwind, F);
    kernels::scatter_update_atomic(ExecSpace(), mv, q, F, dt, scratch, out);
  });
  const double nc = m.n_owned, nf = m.n_faces, ncf = 2.0 * m.n_interior_faces + (m.n_faces - m.n_interior_faces);
  const double csr = 4 * (nc + 1) + ncf * (4 + 8);  // offsets, faces, signs
  const double fcb = nf * 8;                        // face_cells: 2 ints
  // Flux+gather: q read, U read, face_cells read, F written then read, CSR + volume read, out written.
  r.bytes_fg = 8 * nc * nk + 8 * nf + fcb + 8 * nf * nk + csr + 8 * nc + 8 * nc * nk;
  // Full step, each distinct View once: q, stage buffer(s), F, U, face_cells, CSR, volume, beta,
  // two alpha buffers, gradient and centroids for MUSCL.
  r.bytes_step = 8 * nc * nk * (rk >= 3 ? 3 : 2) + 8 * nf * nk + 8 * nf + fcb + csr + 8 * nc + 8 * nc * nk + 16 * nc;
  if (lim != kernels::Limiter::Upwind) r.bytes_step += 8 * nc * nk * 3 + 24 * nc;
  return r;
}



}  // namespace

int main(int argc, char** argv) {
  Kokkos::initialize(argc, argv);
  {
    const bool tiny = perf::has_flag(argc, argv, "--tiny");
    const Index n = tiny ? 16 : 100;  // 100^3 = 1M cells
    const int nk = 5;
    const int reps = tiny ? 2 : 5;
    const double stream = perf::stream_triad_bandwidth(tiny ? (1u << 20) : (1u << 25));
    std::printf("granflow transport benchmark: backend %s, %d threads, %d^3 = %d cells, %d classes\n",
                ExecSpace::name(), ExecSpace().concurrency(), n, n * n * n, nk);
    std::printf("STREAM triad (same process): %.2f GB/s\n\n", stream / 1e9);
    if (perf::has_flag(argc, argv, "--stream-only")) {  // perf/mpi_scaling.py: the bandwidth alone
      Kokkos::finalize();
      return 0;
    }
    BoxSpec b;
    b.n = {n, n, n};
    const MeshSource natural = box_source(b);
    struct Order {
      const char* name;
      MeshSource src;
    };
    std::vector<Order> orders;
    orders.push_back({"natural (lexicographic)", natural});
    orders.push_back({"reverse Cuthill-McKee", renumber_rcm(natural)});
    orders.push_back({"random shuffle", shuffled(natural, 7)});
    orders.push_back({"shuffle + RCM", renumber_rcm(shuffled(natural, 7))});
    std::printf("%-24s %-22s %12s %10s %10s\n", "cell order", "kernel", "Mcell-upd/s", "GB/s", "of STREAM");
    for (auto& o : orders) {
      const auto t0 = std::chrono::steady_clock::now();
      Mesh m = build_mesh(o.src);
      const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      for (int variant = 0; variant < 2; ++variant) {
        const auto lim = variant == 0 ? kernels::Limiter::Upwind : kernels::Limiter::VanLeer;
        const int rk = variant == 0 ? 1 : 2;
        const Result r = measure(m, nk, lim, rk, reps);
        const double cells = m.n_owned;
        auto row = [&](const char* what, double s, double bytes) {
          std::printf("%-24s %-22s %12.2f %10.2f %10.3f\n", o.name, what, cells / s / 1e6, bytes / s / 1e9,
                      bytes / s / stream);
        };
        if (variant == 0) {
          row("flux+gather", r.flux_gather_s, r.bytes_fg);
          row("flux+atomic scatter", r.atomic_s, r.bytes_fg);
          row("step upwind/Euler", r.step_s, r.bytes_step);
          if (r.sweeps != 1) std::printf("  (packing limiter needed %d sweeps)\n", r.sweeps);
        } else {
          row("step MUSCL/SSP-RK2", r.step_s, r.bytes_step);
        }
      }
      std::printf("%-24s (mesh build %.2f s, %.0f device bytes/cell for the mesh)\n", o.name, build_s,
                  static_cast<double>(m.device_bytes()) / m.n_owned);
    }
  }
  Kokkos::finalize();
  return 0;
}
