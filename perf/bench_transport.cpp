// SPDX-License-Identifier: BSD-3-Clause
// Transport-step benchmark on a 3D hex box (>= 1M cells, 5 classes by default): cell updates/s,
// the bandwidth of the byte model (struct Sizes: what each pass must read and write, see
// perf/README.md) and its ratio to the STREAM triad measured in the same run, bytes per
// class-cell update and launches per call; the fused upwind pass and the two-kernel flux+gather
// it replaces, the atomic-scatter variant, the full bounded step (upwind/Euler and
// MUSCL/SSP-RK2, fused and general path), and cell orderings (natural, RCM, random shuffle
// standing in for an unordered imported mesh).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <random>

#include "atomic_scatter.hpp"
#include "gather_bound.hpp"
#include "bench_common.hpp"
#include "core/generators.hpp"
#include "kernels/cell_update.hpp"
#include "kernels/face_flux.hpp"
#include "kernels/fused_stage.hpp"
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

// The byte model: what each pass must read and write, every View counted once per pass (its
// neighbours' entries are taken to come from cache). Sizes per cell, face and CSR entry:
struct Sizes {
  double nc, nf, nb, ncf, nk;
  explicit Sizes(const Mesh& m, int k)
      : nc(m.n_owned),
        nf(m.n_faces),
        nb(m.n_faces - m.n_interior_faces),
        ncf(2.0 * m.n_interior_faces + (m.n_faces - m.n_interior_faces)),
        nk(k) {}
  double field() const { return 8 * nc * nk; }             // one cell x class array
  double connectivity() const { return 4 * (nc + 1) + 4 * ncf + 8 * nf; }  // CSR offsets, faces; face_cells
  // One fused stage pass: q_in, (q_base), q_out, U, connectivity, volumes, boundary fluxes.
  double fused_pass(bool with_base) const {
    return field() * (with_base ? 3 : 2) + 8 * nf + connectivity() + 8 * nc + 8 * nb * nk;
  }
  // One gradient pass: q_in read, the gradient written, centroids and connectivity read.
  double gradient_pass() const { return field() + 3 * field() + 24 * nc + connectivity(); }
  // The MUSCL fused pass also reads the gradient and the centroids.
  double muscl_pass(bool with_base) const { return fused_pass(with_base) + 3 * field() + 24 * nc; }
  // Compulsory traffic of a step: upwind/Euler one fused pass; MUSCL/SSP-RK2 two stages of
  // gradient + fused pass (the second also reads q_base).
  double step(bool muscl, int rk) const {
    if (!muscl) return rk == 1 ? fused_pass(false) : fused_pass(false) + (rk - 1) * fused_pass(true);
    return 2 * gradient_pass() + muscl_pass(false) + (rk - 1) * muscl_pass(true);
  }
  // The two-kernel pair: q, U, face_cells read, F written then read, CSR (with signs) and volumes
  // read, the result written.
  double pair() const { return 2 * field() + 8 * nf + 8 * nf + 2 * 8 * nf * nk + 4 * (nc + 1) + 12 * ncf + 8 * nc; }
};

struct Row {
  std::string what;
  double s, bytes;
  std::pair<long, long> launches;  // kernels, deep copies per call
  int sweeps = 1;
};

bool g_kernel_times = false;  // --kernels: time per kernel of each step variant

std::vector<Row> measure(const Mesh& m, int nk, int reps) {
  const Sizes z(m, nk);
  std::vector<Row> rows;
  // Uniform flow through the box: inflow on the min faces, outflow on the max faces, so the field is
  // divergence-free and the packing limiter's first sweep already finds nothing to limit (as in
  // full material); a compressing field would pile material against walls and iterate.
  std::vector<PatchBC> bcs(m.patches.size());
  for (std::size_t p = 0; p < m.patches.size(); ++p) {
    const std::string& name = m.patches[p].name;
    if (name.find("min") != std::string::npos) bcs[p] = PatchBC{BCKind::Inflow, std::vector<Real>(nk, 0.1)};
    if (name.find("max") != std::string::npos) bcs[p] = PatchBC{BCKind::Outflow, {}};
  }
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
  const MeshViews mv = m.views();
  Real dt = 0;
  for (int variant = 0; variant < 4; ++variant) {
    const bool muscl = variant >= 2, fused = variant % 2 == 0;
    TransportOptions o;
    o.limiter = muscl ? kernels::Limiter::VanLeer : kernels::Limiter::Upwind;
    o.rk_order = muscl ? 2 : 1;
    o.cfl = 0.5;
    o.fused = fused;
    Transport tr(m, nk, o, bcs, false);
    dt = tr.stable_dt(U);
    Row r;
    r.what = std::string(muscl ? "step MUSCL/SSP-RK2" : "step upwind/Euler") + (fused ? "" : " (general)");
    r.launches = perf::launches_of([&] { tr.step(q, U, dt); });
    r.s = perf::time_best(reps, [&] { tr.step(q, U, dt); });
    if (g_kernel_times) {
      perf::KernelTimer timer;
      for (int i = 0; i < reps; ++i) tr.step(q, U, dt);
      Kokkos::fence();  // the last kernel ended
      timer.print(muscl ? (fused ? "MUSCL/SSP-RK2 fused" : "MUSCL/SSP-RK2 general") : (fused ? "upwind/Euler fused" : "upwind/Euler general"),
                  reps);
    }
    r.sweeps = fused ? 1 : tr.last_limiter_sweeps();
    if (fused && tr.fused_fallbacks() > 0) std::printf("  (%ld stages left the fused pass)\n", tr.fused_fallbacks());
    r.bytes = z.step(muscl, o.rk_order);
    rows.push_back(r);
  }
  // The minimal kernels: the fused upwind pass alone, and the two-kernel flux + gather it replaces.
  FaceField F(GF_LABEL("bench_F"), m.n_faces, nk);
  CellField out(GF_LABEL("bench_out"), m.n_local, nk), scratch(GF_LABEL("bench_scratch"), m.n_local, nk);
  const auto upwind = kernels::upwind_face_flux<MemSpace>(mv, U, q);
  auto fused_pass = [&] { kernels::fused_stage(ExecSpace(), mv, upwind, U, F, FaceField(), q, q, dt, 0.0, 1.0, 0.64, out); };
  rows.insert(rows.begin(), Row{"fused flux+gather", perf::time_best(reps, fused_pass), z.fused_pass(false),
                                perf::launches_of(fused_pass)});
  if (nk == 5) {  // the ceiling: the same bytes without the bound test (perf/gather_bound.hpp)
    auto bound = [&] { kernels::gather_bound_n<5>(ExecSpace(), mv, U, q, dt, out); };
    rows.insert(rows.begin() + 1, Row{"gather bound (no test)", perf::time_best(reps, bound), z.fused_pass(false),
                                      perf::launches_of(bound)});
  }
  auto pair = [&] {
    kernels::interior_flux(ExecSpace(), mv, U, q, GradField(), kernels::Limiter::Upwind, F);
    kernels::gather_update(ExecSpace(), mv, q, q, F, FaceField(), dt, 0.0, 1.0, out);
  };
  rows.insert(rows.begin() + (nk == 5 ? 2 : 1), Row{"flux+gather, 2 kernels", perf::time_best(reps, pair), z.pair(), perf::launches_of(pair)});
  auto atomic = [&] {
    kernels::interior_flux(ExecSpace(), mv, U, q, GradField(), kernels::Limiter::Upwind, F);
    kernels::scatter_update_atomic(ExecSpace(), mv, q, F, dt, scratch, out);
  };
  rows.insert(rows.begin() + (nk == 5 ? 3 : 2), Row{"flux+atomic scatter", perf::time_best(reps, atomic), z.pair(), perf::launches_of(atomic)});
  return rows;
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::initialize(argc, argv);
  {
    const bool tiny = perf::has_flag(argc, argv, "--tiny");
    // --n N: an N^3 box instead (100^3 = 1M cells); --natural: the natural order only;
    // --kernels: the time of each kernel in each step variant.
    Index n = tiny ? 16 : 100;
    for (int i = 1; i + 1 < argc; ++i)
      if (std::strcmp(argv[i], "--n") == 0) n = std::max(2, std::atoi(argv[i + 1]));
    const bool natural_only = perf::has_flag(argc, argv, "--natural");
    g_kernel_times = perf::has_flag(argc, argv, "--kernels");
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
    if (!natural_only) {
      orders.push_back({"reverse Cuthill-McKee", renumber_rcm(natural)});
      orders.push_back({"random shuffle", shuffled(natural, 7)});
      orders.push_back({"shuffle + RCM", renumber_rcm(shuffled(natural, 7))});
    }
    std::printf("%-24s %-30s %10s %9s %9s %8s %9s\n", "cell order", "kernel", "Mcell/s", "GB/s", "of STREAM", "B/upd",
                "launches");
    for (auto& o : orders) {
      const auto t0 = std::chrono::steady_clock::now();
      Mesh m = build_mesh(o.src);
      const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double cells = m.n_owned;
      for (const Row& r : measure(m, nk, reps)) {
        // Mcell/s: cells (of nk classes each) advanced per second; B/upd: model bytes per
        // class-cell update; launches: kernels + deep copies per call.
        std::printf("%-24s %-30s %10.2f %9.2f %9.3f %8.1f %5ld+%ld\n", o.name, r.what.c_str(), cells / r.s / 1e6,
                    r.bytes / r.s / 1e9, r.bytes / r.s / stream, r.bytes / (cells * nk), r.launches.first, r.launches.second);
        if (r.sweeps != 1) std::printf("  (packing limiter needed %d sweeps)\n", r.sweeps);
      }
      std::printf("%-24s (mesh build %.2f s, %.0f device bytes/cell for the mesh)\n", o.name, build_s,
                  static_cast<double>(m.device_bytes()) / m.n_owned);
    }
  }
  Kokkos::finalize();
  return 0;
}
