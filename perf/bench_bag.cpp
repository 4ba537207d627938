// SPDX-License-Identifier: BSD-3-Clause
// bag_storage benchmark: wall time per simulated day for the paper strip at the default
// resolution (125 cells), at 10x cells (1250), and for a 2D quarter cross-section of >= 100k cells
// (320 x 320), with outputs off. Rate: cell-steps/s and the effective memory bandwidth of the CG
// solves, as a ratio to a STREAM-triad bandwidth measured in the same run.
// Usage: bench_bag [--tiny]  (tiny: seconds; registered in ctest)
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <typeinfo>
#include <vector>

#include "core/types.hpp"
#include "io/case.hpp"
#include "io/output.hpp"
#include "scenes/scene.hpp"

using namespace granflow;

namespace {

// perf/CMakeLists gives benches no cases path: find cases/ next to this source file's folder.
std::string cases_dir() {
  std::string f = __FILE__;
  for (int k = 0; k < 2; ++k) f = f.substr(0, f.find_last_of('/'));
  return f + "/cases";
}

double triad_bandwidth(Index n, int reps) {
  ScalarField a("granflow::bench::a", n), b("granflow::bench::b", n), c("granflow::bench::c", n);
  Kokkos::deep_copy(b, 1.0);
  Kokkos::deep_copy(c, 2.0);
  double best = 0;
  for (int r = 0; r < reps; ++r) {
    Kokkos::fence();  // time the kernel alone
    const auto t0 = std::chrono::steady_clock::now();
    Kokkos::parallel_for(
        GF_LABEL("bench::triad"), CellPolicy(0, n), KOKKOS_LAMBDA(Index i) { a(i) = b(i) + 0.5 * c(i); });
    Kokkos::fence();  // the kernel has finished
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::max(best, 3.0 * sizeof(Real) * n / s);
  }
  return best;
}

struct Result {
  long cells = 0, steps = 0;
  double wall_s = 0, sim_s = 0, cg_iterations = 0, nnz = 0;
};

Result run(const std::vector<std::string>& overrides, const std::string& tag) {
  auto cf = CaseFile::load(cases_dir() + "/paper_bag.yaml", overrides);
  auto scene = make_scene(cf->root());
  cf->check_unknown_keys();
  const std::string out = "/tmp/granflow_bench_bag_" + tag;
  prepare_output_dir(out, true);
  Kokkos::fence();  // nothing pending before the clock starts
  const auto t0 = std::chrono::steady_clock::now();
  const Json s = scene->run(RunContext{out, cf->resolved_yaml(), false});
  Kokkos::fence();  // all kernels done
  Result r;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cells = s["cells"].get<long>();
  r.steps = s["steps"].get<long>();
  r.sim_s = s["final_time_s"].get<double>();
  r.nnz = s["matrix_nnz"].get<double>();
  r.cg_iterations = s["vapour_solves"].get<double>() * s["mean_cg_iterations_vapour"].get<double>() +
                    r.steps * s["picard_passes"].get<double>() * s["mean_cg_iterations_heat"].get<double>();
  return r;
}

void report(const char* name, const Result& r, double triad) {
  // Bytes per CG iteration: spmv (values + column index per entry, x gather, y write), 2 dots,
  // 3 axpby, the Jacobi multiply: ~ nnz * 12 + n * (16 + 32 + 72 + 24) bytes.
  const double bytes = r.cg_iterations * (r.nnz * (sizeof(Real) + sizeof(Index)) + r.cells * 144.0);
  const double bw = bytes / r.wall_s;
  std::printf("%-28s cells %8ld  steps %6ld  wall %8.3f s  per simulated day %9.3f s  %.3e cell-steps/s  "
              "CG %.0f it  %.2f GB/s = %.2f x triad\n",
              name, r.cells, r.steps, r.wall_s, r.wall_s * 86400.0 / r.sim_s, r.cells * r.steps / r.wall_s,
              r.cg_iterations, bw / 1e9, bw / triad);
}

}  // namespace

int main(int argc, char** argv) {
  const bool tiny = argc > 1 && std::strcmp(argv[1], "--tiny") == 0;
  Kokkos::initialize(argc, argv);
  {
    const double triad = triad_bandwidth(tiny ? 1 << 20 : 1 << 24, tiny ? 3 : 10);
    std::printf("bench_bag: Kokkos %s, STREAM triad %.2f GB/s\n", typeid(ExecSpace).name(), triad / 1e9);
    const std::vector<std::string> quiet{"outputs.times_s=[0]", "outputs.profiles_csv=false", "outputs.fields_hdf5=false"};
    auto with = [&](std::vector<std::string> a) {
      a.insert(a.end(), quiet.begin(), quiet.end());
      return a;
    };
    const std::string day = tiny ? "time.end_s=3600" : "time.end_s=86400";
    report("strip, default (125 cells)", run(with({day}), "default"), triad);
    report("strip, 10x cells", run(with({day, "mesh.wall_cells=50", "mesh.bulk_cells=1200", "mesh.first_bulk_cell_m=1e-4"}),
                                   "10x"),
           triad);
    const std::string n2 = tiny ? "40" : "320";
    const std::string box = "mesh={type: box, cells: [" + n2 + ", " + n2 + ", 1], lower: [0, 0, 0], upper: [0.6, 0.6, 0.01]}";
    report(tiny ? "2D quarter section (tiny)" : "2D quarter section >= 100k",
           run(with({box, "geometry.wall_patches=xmin,ymin", tiny ? "geometry.wall_thickness_m=0.01" : "geometry.wall_thickness_m=0.005",
                     "boundaries={xmin: {heat: film, ambient: {type: square, high_c: 40, low_c: 10}},"
                     " ymin: {heat: film, ambient: {type: square, high_c: 40, low_c: 10}}}",
                     tiny ? "time.end_s=120" : "time.end_s=3600"}),
               "box"),
           triad);
  }
  Kokkos::finalize();
  return 0;
}
