// SPDX-License-Identifier: BSD-3-Clause
// Traced march, design sweep and diagnostics of the line model.
#include "models/conveying/line_runner.hpp"

#include <cmath>

#include "core/constants.hpp"

namespace granflow::conveying {

int straight_steps(double length, double max_step) {
  const double r = length / max_step;
  const int n = static_cast<int>(std::ceil(r * (1.0 - 1e-12)));
  return n < 1 ? 1 : n;
}

int count_stations(const LineSpec& spec) {
  int s = 0;
  for (const auto& e : spec.elements) s += e.kind == kStraight ? straight_steps(e.length, spec.max_step) + 1 : 2;
  return s;
}

int count_steps(const LineSpec& spec) {
  int s = 0;
  for (const auto& e : spec.elements)
    if (e.kind == kStraight) s += straight_steps(e.length, spec.max_step);
  return s;
}

namespace detail {
// Plain functions holding the kernels (no captured `this`); named namespace, not an anonymous
// one, so that CUDA extended lambdas are allowed in them.
void traced_kernel(const LineModel<MemSpace>& line, const Scenario& sc, const ViewRecorder<MemSpace>& rec,
                   const Kokkos::View<MarchResult*, MemSpace>& out) {
  const LineModel<MemSpace> l = line;
  const Scenario s = sc;
  const ViewRecorder<MemSpace> r = rec;
  Kokkos::parallel_for(
      GF_LABEL("conveyor_march_traced"), Kokkos::RangePolicy<ExecSpace>(0, 1),
      KOKKOS_LAMBDA(const int) { out(0) = march_line(l, s, r); });
}

void sweep_kernel(const LineModel<MemSpace>& line, const Kokkos::View<const Scenario*, MemSpace>& sc,
                  const Kokkos::View<MarchResult*, MemSpace>& out) {
  const LineModel<MemSpace> l = line;
  const NullRecorder none;
  Kokkos::parallel_for(
      GF_LABEL("conveyor_sweep"), Kokkos::RangePolicy<ExecSpace>(0, static_cast<int>(sc.extent(0))),
      KOKKOS_LAMBDA(const int k) { out(k) = march_line(l, sc(k), none); });
}
}  // namespace detail

namespace {
// The trace is LayoutRight on the host whatever the device layout (LayoutLeft on CUDA): mirror,
// then remap on the host (a plain copy where the layouts already agree).
void copy_to_host(Kokkos::View<double**, HostMemSpace>& dst, const Kokkos::View<double**, MemSpace>& src) {
  auto m = Kokkos::create_mirror_view_and_copy(HostMemSpace(), src);
  dst = Kokkos::View<double**, HostMemSpace>(src.label(), m.extent(0), m.extent(1));
  Kokkos::deep_copy(dst, m);
}
void copy_to_host(Kokkos::View<double***, HostMemSpace>& dst, const Kokkos::View<double***, MemSpace>& src) {
  auto m = Kokkos::create_mirror_view_and_copy(HostMemSpace(), src);
  dst = Kokkos::View<double***, HostMemSpace>(src.label(), m.extent(0), m.extent(1), m.extent(2));
  Kokkos::deep_copy(dst, m);
}
}  // namespace

LineTrace run_traced(const LineModel<MemSpace>& line, const Scenario& sc, int n_stations) {
  const int n = line.n_classes, ne = line.n_elements;
  ViewRecorder<MemSpace> rec;
  rec.stations = Kokkos::View<double**, MemSpace>(GF_LABEL("trace_station"), n_stations, 4 + n);
  rec.elements = Kokkos::View<double**, MemSpace>(GF_LABEL("trace_element"), ne, 3 + 2 * n);
  rec.impact_velocity = Kokkos::View<double**, MemSpace>(GF_LABEL("trace_impact_v"), ne, n);
  rec.impact_operator = Kokkos::View<double***, MemSpace>(GF_LABEL("trace_impact_x"), ne, n, n);
  rec.approach_ratio = Kokkos::View<double**, MemSpace>(GF_LABEL("trace_approach"), ne, n);
  Kokkos::View<MarchResult*, MemSpace> out(GF_LABEL("trace_result"), 1);
  detail::traced_kernel(line, sc, rec, out);
  LineTrace t;
  t.n_classes = n;
  copy_to_host(t.station, rec.stations);
  copy_to_host(t.element, rec.elements);
  copy_to_host(t.impact_v, rec.impact_velocity);
  copy_to_host(t.impact_x, rec.impact_operator);
  copy_to_host(t.approach, rec.approach_ratio);
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), out);
  t.result = h(0);
  return t;
}

std::vector<MarchResult> run_sweep(const LineModel<MemSpace>& line, const std::vector<Scenario>& scenarios) {
  const int ns = static_cast<int>(scenarios.size());
  Kokkos::View<Scenario*, MemSpace> sc(GF_LABEL("sweep_scenarios"), ns);
  auto hsc = Kokkos::create_mirror_view(sc);
  for (int k = 0; k < ns; ++k) hsc(k) = scenarios[k];
  Kokkos::deep_copy(sc, hsc);
  Kokkos::View<MarchResult*, MemSpace> out(Kokkos::view_alloc(Kokkos::WithoutInitializing, GF_LABEL("sweep_results")), ns);
  detail::sweep_kernel(line, sc, out);
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), out);
  return std::vector<MarchResult>(h.data(), h.data() + ns);
}

double acceleration_length(const LineSpec& spec, const Scenario& sc, double d, double v0, double fraction,
                           double max_length) {
  StraightParams sp;
  sp.n = 1;
  sp.d[0] = d;
  sp.mdot[0] = 0.0;
  sp.pipe_d = sc.diameter;
  sp.area = 0.25 * kPi * sc.diameter * sc.diameter;
  sp.sin_b = 0.0;
  sp.cos_b = 1.0;
  sp.g = spec.g;
  sp.gas = spec.gas;
  sp.gas.isothermal = 0;
  sp.solids = spec.solids;
  sp.strand = 1;
  sp.rho_inlet = spec.gas.inlet_pressure / (spec.gas.gas_constant * spec.gas.temperature);
  sp.u_inlet = sc.air_flow / sp.area;
  sp.air_mass_flow = sp.rho_inlet * sc.air_flow;
  sp.f = line_friction_factor(sp);
  const GasState gs = gas_state(sp, spec.gas.inlet_pressure);
  StraightParams disp = sp;
  disp.strand = 0;
  const double veq = equilibrium_velocity(disp, gs, 0);
  const double target = fraction * veq;
  sp.p_start = spec.gas.inlet_pressure;
  double y[2] = {v0 * v0, 0.0};  // (v^2, dp)
  const double h = spec.max_step;
  double s = 0.0;
  if (v0 >= target) return 0.0;
  while (s < max_length) {
    const double prev = std::sqrt(y[0]);
    rk4_step(sp, s, h, y);
    s += h;
    if (!(y[0] > 0.0)) return -1.0;
    const double v = std::sqrt(y[0]);
    if (v >= target) return s - h * (v - target) / (v - prev);  // linear within the step
  }
  return -1.0;
}

const char* march_status_name(int status) {
  switch (status) {
    case kMarchOk: return "ok";
    case kImpactBelowTable: return "impact_velocity_below_table";
    case kImpactAboveTable: return "impact_velocity_above_table";
    case kImpactNegative: return "extrapolated_breakage_negative";
    case kStalled: return "particles_stalled";
    case kPressureLost: return "pressure_lost";
    case kNotFinite: return "not_finite";
    case kChoked: return "air_choked";
    default: return "unknown";
  }
}

}  // namespace granflow::conveying
