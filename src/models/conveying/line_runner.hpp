// SPDX-License-Identifier: BSD-3-Clause
// Host side of the line model: the pipeline description, its copy into Views, the traced march of
// one scenario (every station recorded) and the design sweep (all scenarios in one parallel_for).
#pragma once

#include <string>
#include <vector>

#include "models/breakage/breakage_operator.hpp"
#include "models/conveying/line_model.hpp"

namespace granflow::conveying {

struct ElementSpec {
  int kind = kStraight;
  double length = 0;            // straight, m
  double inclination = 0;       // straight, rad (positive upward)
  double angle = 0;             // bend, rad
  double radius = 0;            // bend centre-line radius, m
  double impact_angle = 1.5707963267948966;  // bend, rad (90 deg: Christakis et al. §2.2 ref. [15])
  double loss_coefficient = 0;  // bend air minor loss, -
};

struct LineSpec {
  std::vector<ElementSpec> elements;
  std::vector<double> diameters;       // particle diameter by class, m
  std::vector<double> inlet_fraction;  // inlet mass fraction by class
  breakage::BreakageOperator breakage;
  GasModel gas;
  SolidsModel solids;
  double max_step = 0.01;  // largest RK4 step along a straight, m
  double g = kStandardGravity;
};

int straight_steps(double length, double max_step);
// Stations of a traced march: every straight gives steps + 1, every bend 2.
int count_stations(const LineSpec& spec);
int count_steps(const LineSpec& spec);

template <class M>
LineModel<M> make_line_model(const LineSpec& spec) {
  const int ne = static_cast<int>(spec.elements.size());
  const int n = static_cast<int>(spec.diameters.size());
  Kokkos::View<int*, M> kind(GF_LABEL("line_kind"), ne), steps(GF_LABEL("line_steps"), ne);
  Kokkos::View<double**, M> geom(GF_LABEL("line_geom"), ne, kGeomColumns);
  Kokkos::View<double*, M> dia(GF_LABEL("line_diameter"), n), frac(GF_LABEL("line_inlet_fraction"), n);
  auto hk = Kokkos::create_mirror_view(kind);
  auto hs = Kokkos::create_mirror_view(steps);
  auto hg = Kokkos::create_mirror_view(geom);
  auto hd = Kokkos::create_mirror_view(dia);
  auto hf = Kokkos::create_mirror_view(frac);
  Kokkos::deep_copy(hg, 0.0);
  for (int e = 0; e < ne; ++e) {
    const auto& el = spec.elements[e];
    hk(e) = el.kind;
    hs(e) = el.kind == kStraight ? straight_steps(el.length, spec.max_step) : 0;
    hg(e, kLength) = el.length;
    hg(e, kSinIncl) = std::sin(el.inclination);
    hg(e, kCosIncl) = std::cos(el.inclination);
    hg(e, kBendAngle) = el.angle;
    hg(e, kBendRadius) = el.radius;
    hg(e, kSinImpact) = std::sin(el.impact_angle);
    hg(e, kCosImpact) = std::cos(el.impact_angle);
    hg(e, kLossCoefficient) = el.loss_coefficient;
  }
  for (int i = 0; i < n; ++i) {
    hd(i) = spec.diameters[i];
    hf(i) = spec.inlet_fraction[i];
  }
  Kokkos::deep_copy(kind, hk);
  Kokkos::deep_copy(steps, hs);
  Kokkos::deep_copy(geom, hg);
  Kokkos::deep_copy(dia, hd);
  Kokkos::deep_copy(frac, hf);
  LineModel<M> line;
  line.n_classes = n;
  line.n_elements = ne;
  line.kind = kind;
  line.steps = steps;
  line.geom = geom;
  line.diameter = dia;
  line.inlet_fraction = frac;
  line.breakage = breakage::make_operator_views<M>(spec.breakage);
  line.gas = spec.gas;
  line.solids = spec.solids;
  line.g = spec.g;
  return line;
}

// Stores everything one march sees (memory space M).
template <class M>
struct ViewRecorder {
  Kokkos::View<double**, M> stations;   // (stations, 4 + n): x, element, u, p, v_0..v_{n-1}
  Kokkos::View<double**, M> elements;   // (elements, 3 + 2n): x, u, p, mdot_0.., v_0..
  Kokkos::View<double**, M> impact_velocity;  // (elements, n) impact normal velocity (bends)
  Kokkos::View<double***, M> impact_operator;  // (elements, n, n) breakage operator applied (bends)
  Kokkos::View<double**, M> approach_ratio;  // (elements, n) v / v_equilibrium at a straight's end

  KOKKOS_INLINE_FUNCTION void station_row(int k, double x, int e, double u, double p, const double* v, int n) const {
    if (k >= static_cast<int>(stations.extent(0))) return;
    stations(k, 0) = x;
    stations(k, 1) = e;
    stations(k, 2) = u;
    stations(k, 3) = p;
    for (int i = 0; i < n; ++i) stations(k, 4 + i) = v[i];
  }
  KOKKOS_INLINE_FUNCTION void station(int k, double x, int e, double u, double p, const double* v, int n) const {
    station_row(k, x, e, u, p, v, n);
  }
  KOKKOS_INLINE_FUNCTION void element_end(int e, double x, double u, double p, const double* m, const double* v,
                                          int n) const {
    elements(e, 0) = x;
    elements(e, 1) = u;
    elements(e, 2) = p;
    for (int i = 0; i < n; ++i) {
      elements(e, 3 + i) = m[i];
      elements(e, 3 + n + i) = v[i];
    }
  }
  KOKKOS_INLINE_FUNCTION void impact(int e, const double* vn, const double* xm, int n) const {
    for (int j = 0; j < n; ++j) {
      impact_velocity(e, j) = vn[j];
      for (int i = 0; i < n; ++i) impact_operator(e, i, j) = xm[i * n + j];
    }
  }
  KOKKOS_INLINE_FUNCTION void approach(int e, const double* ratio, int n) const {
    for (int i = 0; i < n; ++i) approach_ratio(e, i) = ratio[i];
  }
};

// Host copy of a traced march.
struct LineTrace {
  MarchResult result;
  int n_classes = 0;
  Kokkos::View<double**, HostMemSpace> station, element, impact_v, approach;
  Kokkos::View<double***, HostMemSpace> impact_x;
};

// Marches one scenario on the device recording every station; copies the trace to the host.
LineTrace run_traced(const LineModel<MemSpace>& line, const Scenario& sc, int n_stations);

// All scenarios in one parallel_for (one scenario per thread); results copied to the host.
std::vector<MarchResult> run_sweep(const LineModel<MemSpace>& line, const std::vector<Scenario>& scenarios);

// Distance a single dispersed particle of diameter d needs in a long horizontal straight to go
// from v0 to `fraction` of its equilibrium velocity (host RK4 with the line's right-hand side;
// incompressible inlet gas state). Returns a negative value if not reached within max_length.
double acceleration_length(const LineSpec& spec, const Scenario& sc, double d, double v0, double fraction,
                           double max_length = 1000.0);

const char* march_status_name(int status);

}  // namespace granflow::conveying
