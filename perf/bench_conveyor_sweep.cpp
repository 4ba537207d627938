// SPDX-License-Identifier: BSD-3-Clause
// Design-sweep throughput of the conveyor line march: scenarios/s for 1e4 scenarios (air flow x
// solids rate) on the paper's pipeline, one scenario per thread in one parallel_for, the cost per
// scenario-element, and the ratio to a limit measured in the same run: the time the same number
// of drag evaluations' pow() calls alone take (the march cannot be cheaper than its transcendental
// functions). --tiny: 100 scenarios (ctest).
#include <Kokkos_Core.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "core/constants.hpp"
#include "models/breakage/impact_table.hpp"
#include "models/conveying/line_runner.hpp"

using namespace granflow;
using namespace granflow::conveying;

namespace {


LineSpec paper_line() {
  LineSpec s;
  auto st = [](double len, double incl_deg) {
    ElementSpec e;
    e.kind = kStraight;
    e.length = len;
    e.inclination = incl_deg * kPi / 180.0;
    return e;
  };
  ElementSpec b;
  b.kind = kBend;
  b.angle = 0.5 * kPi;
  b.radius = 0.3;
  b.loss_coefficient = 0.2;
  // Same layout, material and numerics as cases/paper_conveyor.yaml.
  s.elements = {st(6, 0), b, st(3, 90), b, st(3, 0), b, st(2.5, 0), b, st(2, 0), b, st(1.5, 0)};
  s.diameters = {4.5033e-3, 3.1843e-3, 1.8385e-3, 0.8062e-3, 0.25e-3};
  s.inlet_fraction = {0.7, 0.0, 0.3, 0.0, 0.0};
  s.gas.viscosity = air_viscosity_sutherland(293.15);
  s.gas.isothermal = 1;
  s.gas.inlet_pressure = 125000.0;
  s.solids.density = 1600;
  s.solids.inlet_velocity = 1.0;
  s.solids.wall_friction = 0.4;
  s.solids.restitution = 0.5;
  s.solids.friction_factor = 0.002;
  s.solids.strand_length = 0.5;
  s.solids.strand_drag_factor = 0.5;
  s.max_step = 0.005;
  const auto table = (std::filesystem::path(__FILE__).parent_path() / ".." / "cases" / "data" /
                      "friable_impact_tests.csv").string();
  const auto fits = breakage::regress_breakage_matrices(breakage::read_impact_tests(table, 5), 5, table);
  s.breakage.n = 5;
  s.breakage.velocities.push_back(0.0);
  s.breakage.matrices.push_back(breakage::BreakageMatrix::identity(5));
  for (const auto& f : fits) {
    s.breakage.velocities.push_back(f.velocity);
    s.breakage.matrices.push_back(f.matrix);
  }
  return s;
}

// Limit: n pow() calls with a data dependence chain broken into independent lanes, as in the
// march (one C_D pow per class per RHS evaluation), reduced so the compiler cannot drop them.
double pow_time(long n) {
  Kokkos::View<double*, MemSpace> out(GF_LABEL("bench_pow_out"), 1);
  Kokkos::fence();  // idle device before timing
  const auto t0 = std::chrono::steady_clock::now();
  double sum = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("bench_pow"), Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const long k, double& acc) { acc += math::pow(1000.0 + 1e-3 * (k & 1023), 0.687); }, sum);
  Kokkos::fence();  // end of the timed pow loop
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (sum == 42.0) std::printf("unlikely\n");
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::initialize(argc, argv);
  int rc = 0;
  {
    bool tiny = false;
    for (int i = 1; i < argc; ++i)
      if (!std::strcmp(argv[i], "--tiny")) tiny = true;
    const int na = tiny ? 10 : 100, nm = tiny ? 10 : 100;
    const LineSpec spec = paper_line();
    const auto line = make_line_model<MemSpace>(spec);
    std::vector<Scenario> sc;
    for (int a = 0; a < na; ++a)
      for (int m = 0; m < nm; ++m) sc.push_back(Scenario{0.035 + 0.025 * a / (na - 1), 0.3 + 0.9 * m / (nm - 1), 0.053});
    run_sweep(line, std::vector<Scenario>(sc.begin(), sc.begin() + 4));  // warm-up (allocations, first touch)
    Kokkos::fence();  // warm-up done before timing
    const auto t0 = std::chrono::steady_clock::now();
    const auto res = run_sweep(line, sc);  // fences inside: results are copied back to the host
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    int ok = 0;
    for (const auto& r : res) ok += r.status == kMarchOk;
    const int ns = static_cast<int>(sc.size());
    const int ne = static_cast<int>(spec.elements.size());
    const long steps = count_steps(spec);
    const long pows = static_cast<long>(ns) * steps * 4 * 5;  // 4 RHS per RK4 step, 5 classes
    const double tpow = pow_time(pows);
    std::printf("bench_conveyor_sweep: backend %s, %d scenarios x %d elements (%ld RK4 steps, 5 classes), %d ok\n",
                ExecSpace::name(), ns, ne, steps, ok);
    std::printf("  sweep wall time          %.4f s\n", wall);
    std::printf("  scenarios/s              %.1f\n", ns / wall);
    std::printf("  cost per scenario-element %.3e s\n", wall / (static_cast<double>(ns) * ne));
    std::printf("  cost per RK4 step-class  %.3e s\n", wall / (static_cast<double>(ns) * steps * 5));
    std::printf("  limit: %ld pow() calls    %.4f s; sweep / limit = %.2f\n", pows, tpow, wall / tpow);
    if (ok == 0) rc = 1;
  }
  Kokkos::finalize();
  return rc;
}
