// SPDX-License-Identifier: BSD-3-Clause
// Line-model physics: single-particle acceleration against an independent adaptive RK45
// (Dormand-Prince) written here, particle never faster than air, RK4 step-halving convergence,
// air-only pressure drop against Darcy-Weisbach with Blasius and Colebrook, bend deceleration,
// mass-flow conservation, stalling, and sweep = traced march.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "core/constants.hpp"
#include "models/breakage/breakage_matrix.hpp"
#include "models/conveying/line_runner.hpp"

using namespace granflow;
using namespace granflow::conveying;

namespace {


// Two classes, no breakage (Vogel-Peukert with f_mat = 0 gives S = 0 at every velocity).
LineSpec base_spec(std::vector<ElementSpec> elements) {
  LineSpec s;
  s.elements = std::move(elements);
  s.diameters = {4.5e-3, 1.0e-3};
  s.inlet_fraction = {0.7, 0.3};
  s.breakage.kind = breakage::OperatorKind::VogelPeukert;
  s.breakage.n = 2;
  s.breakage.selection = {0.0, 0.0, 1.0};
  s.breakage.diameters = s.diameters;
  s.breakage.fragments = breakage::BreakageMatrix::identity(2);
  s.gas.temperature = 293.15;
  s.gas.inlet_pressure = 101325.0;
  s.gas.viscosity = air_viscosity_sutherland(293.15);
  s.solids.density = 1600.0;
  s.solids.inlet_velocity = 1.0;
  s.solids.wall_friction = 0.4;
  s.solids.restitution = 0.5;
  s.solids.friction_factor = 0.002;
  s.max_step = 0.005;
  return s;
}

ElementSpec straight(double len, double incl_deg = 0.0) {
  ElementSpec e;
  e.kind = kStraight;
  e.length = len;
  e.inclination = incl_deg * kPi / 180.0;
  return e;
}

ElementSpec bend(double radius = 0.3, double k = 0.2) {
  ElementSpec e;
  e.kind = kBend;
  e.angle = 0.5 * kPi;
  e.radius = radius;
  e.loss_coefficient = k;
  return e;
}

LineTrace trace(const LineSpec& s, const Scenario& sc) {
  return run_traced(make_line_model<MemSpace>(s), sc, count_stations(s));
}

// ---- independent reference -------------------------------------------------------------------
// Particle equation written out again from the physics (not from line_model.hpp):
//   v dv/dx = 3/4 (rho_g/rho_p) C_D/d |u-v|(u-v) k(x) - wall(x, v) - g sin(b),
//   C_D = max(24/Re (1 + 0.15 Re^0.687), 0.44) (Re < 1000), 0.44 above; Re = rho_g |u-v| d / mu;
//   strand weight w = exp(-x/L_s): k = 1 - (1-k_s) w, wall = (1-w) lambda v^2/(2D) + w mu_w g |cos b|.
struct RefParticle {
  double rho_g, mu, u, rho_p, d, lambda, D, g, sin_b, cos_b, mu_w, ls, ks;
  double dvdx(double x, double v) const {
    const double rel = u - v;
    const double re = rho_g * std::fabs(rel) * d / mu;
    const double cd = re >= 1000 ? 0.44 : std::max(0.44, 24.0 / re * (1.0 + 0.15 * std::pow(re, 0.687)));
    const double w = ls > 0 ? std::exp(-x / ls) : 0.0;
    const double drag = (1.0 - (1.0 - ks) * w) * 0.75 * (rho_g / rho_p) * cd / d * std::fabs(rel) * rel;
    const double wall = (1.0 - w) * lambda * v * v / (2.0 * D) + w * mu_w * g * std::fabs(cos_b);
    return (drag - wall - g * sin_b) / v;
  }
};

// Dormand-Prince 5(4) with adaptive steps (Hairer, Norsett & Wanner, Solving ODEs I, Table 5.2).
double rk45(const std::function<double(double, double)>& f, double x0, double y0, double x1, double rtol) {
  static const double c[7] = {0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1, 1};
  static const double a[7][6] = {{0},
                                 {1.0 / 5},
                                 {3.0 / 40, 9.0 / 40},
                                 {44.0 / 45, -56.0 / 15, 32.0 / 9},
                                 {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
                                 {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
                                 {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};
  static const double b5[7] = {35.0 / 384, 0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84, 0};
  static const double b4[7] = {5179.0 / 57600, 0, 7571.0 / 16695, 393.0 / 640, -92097.0 / 339200, 187.0 / 2100, 1.0 / 40};
  double x = x0, y = y0, h = 1e-4;
  while (x < x1) {
    if (x + h > x1) h = x1 - x;
    double k[7];
    for (int s = 0; s < 7; ++s) {
      double yi = y;
      for (int j = 0; j < s; ++j) yi += h * a[s][j] * k[j];
      k[s] = f(x + c[s] * h, yi);
    }
    double y5 = y, y4 = y;
    for (int s = 0; s < 7; ++s) {
      y5 += h * b5[s] * k[s];
      y4 += h * b4[s] * k[s];
    }
    const double err = std::fabs(y5 - y4) / (rtol * std::max(std::fabs(y), std::fabs(y5)) + 1e-300);
    if (err <= 1.0) {
      x += h;
      y = y5;
    }
    h *= std::min(4.0, std::max(0.1, 0.9 * std::pow(std::max(err, 1e-16), -0.2)));
  }
  return y;
}

RefParticle reference_for(const LineSpec& s, const Scenario& sc, int cls, double incl_rad, bool strand) {
  const double rho = s.gas.inlet_pressure / (s.gas.gas_constant * s.gas.temperature);
  const double area = 0.25 * kPi * sc.diameter * sc.diameter;
  return RefParticle{rho, s.gas.viscosity, sc.air_flow / area, s.solids.density, s.diameters[cls],
                     s.solids.friction_factor, sc.diameter, s.g, std::sin(incl_rad), std::cos(incl_rad),
                     s.solids.wall_friction, strand ? s.solids.strand_length : 0.0, s.solids.strand_drag_factor};
}

}  // namespace

TEST(Conveying, StraightAccelerationMatchesIndependentRK45) {
  // Horizontal and upward straights, two particle sizes, with and without a strand after a bend.
  // RK4 with h = 5 mm has a global error ~1e-10 relative here (see the step-halving test), so
  // 1e-6 relative against an RK45 run at rtol 1e-12 leaves a wide margin and still fails for any
  // modelling difference (a 1 % change in C_D moves v by > 1e-3).
  const Scenario sc{0.041, 0.61, 0.053};
  for (double incl : {0.0, 30.0, 90.0}) {
    for (int with_bend = 0; with_bend < 2; ++with_bend) {
      auto s = with_bend ? base_spec({bend(), straight(4.0, incl)}) : base_spec({straight(4.0, incl)});
      s.solids.strand_length = 0.5;
      s.solids.strand_drag_factor = 0.5;
      const auto t = trace(s, sc);
      ASSERT_EQ(t.result.status, kMarchOk);
      for (int cls = 0; cls < 2; ++cls) {
        const auto ref = reference_for(s, sc, cls, incl * kPi / 180.0, with_bend == 1);
        // Start: inlet velocity, or the bend exit velocity v e exp(-mu theta) (90 deg impact).
        const double v0 = with_bend ? s.solids.inlet_velocity * s.solids.restitution * std::exp(-0.4 * 0.5 * kPi)
                                    : s.solids.inlet_velocity;
        const int last = static_cast<int>(t.station.extent(0)) - 1;
        const double v_rk45 = rk45([&](double x, double v) { return ref.dvdx(x, v); }, 0.0, v0, 4.0, 1e-12);
        EXPECT_NEAR(t.station(last, 4 + cls) / v_rk45, 1.0, 1e-6)
            << "incl " << incl << " bend " << with_bend << " class " << cls;
        // Midway through the straight as well.
        const int mid = with_bend ? 2 + 400 : 400;  // a bend records 2 stations
        const double x_mid = t.station(mid, 0) - (with_bend ? 0.5 * kPi * 0.3 : 0.0);
        EXPECT_NEAR(x_mid, 2.0, 1e-12);
        const double v_mid = rk45([&](double x, double v) { return ref.dvdx(x, v); }, 0.0, v0, 2.0, 1e-12);
        EXPECT_NEAR(t.station(mid, 4 + cls) / v_mid, 1.0, 1e-6);
      }
    }
  }
}

TEST(Conveying, ParticlesNeverOvertakeTheAir) {
  // Long horizontal and vertical straights at several air velocities: every class at every
  // station stays below the air velocity (drag can only pull a particle up to u; gravity and
  // friction hold it back), and approaches its equilibrium from below.
  // (A riser at 0.03 m3/s, 13.6 m/s, nearly chokes on the 4.5 mm class: holdup and pressure
  // drop blow up, so the vertical line is run at the higher flows only.)
  for (double q : {0.03, 0.041, 0.06}) {
    for (double incl : {0.0, 90.0}) {
      if (incl > 0 && q < 0.04) continue;
      const auto s = base_spec({straight(30.0, incl), bend(), straight(30.0, incl)});
      const auto t = trace(s, Scenario{q, 0.2, 0.053});
      ASSERT_EQ(t.result.status, kMarchOk);
      for (std::size_t k = 0; k < t.station.extent(0); ++k)
        for (int i = 0; i < 2; ++i) EXPECT_LT(t.station(k, 4 + i), t.station(k, 2)) << "station " << k;
      EXPECT_LT(t.result.max_slip_ratio, 1.0);
      EXPECT_LT(t.approach(2, 0), 1.0 + 1e-9);
    }
  }
}

TEST(Conveying, RK4StepHalvingConvergesAtFourthOrder) {
  // Halving the RK4 step must cut the error of the outlet velocity and pressure drop by ~16; the
  // reference is the same march at h/64, and orders in [3.5, 4.6] accept RK4's asymptotic range.
  // Coarse classes only (4.5 and 3.9 mm): their particle Reynolds number stays above 1000, away
  // from the kink of C_D where Schiller-Naumann meets the Newton value (a kink makes any
  // fixed-step method locally second order at the crossing). The line has a riser and strands.
  auto s = base_spec({straight(6.0), bend(), straight(3.0, 90.0), bend(), straight(3.0)});
  s.diameters = {4.5e-3, 3.9e-3};
  s.breakage.diameters = s.diameters;
  s.solids.strand_length = 0.5;
  s.solids.strand_drag_factor = 0.5;
  const Scenario sc{0.041, 0.61, 0.053};
  auto run = [&](const LineSpec& base, double h) {
    auto c = base;
    c.max_step = h;
    const auto t = trace(c, sc);
    EXPECT_EQ(t.result.status, kMarchOk);
    return t.result;
  };
  const double h0 = 0.02;
  const auto ref = run(s, h0 / 64);
  std::vector<double> ev, ep;
  for (double h : {h0, h0 / 2, h0 / 4}) {
    const auto r = run(s, h);
    ev.push_back(std::fabs(r.v_out[1] - ref.v_out[1]) / ref.v_out[1]);
    ep.push_back(std::fabs(r.pressure_drop - ref.pressure_drop) / ref.pressure_drop);
  }
  for (int k = 0; k + 1 < 3; ++k) {
    const double ov = std::log2(ev[k] / ev[k + 1]);
    const double op = std::log2(ep[k] / ep[k + 1]);
    std::printf("step %g: velocity error %.3e order %.2f, pressure error %.3e order %.2f\n", h0 / (1 << k), ev[k], ov,
                ep[k], op);
    EXPECT_GT(ov, 3.5) << "velocity order at h = " << h0 / (1 << k);
    EXPECT_LT(ov, 4.6);
    EXPECT_GT(op, 3.5) << "pressure order at h = " << h0 / (1 << k);
    EXPECT_LT(op, 4.6);
  }
  // With fines crossing the C_D kink the method is no longer formally fourth order, but halving
  // the case files' step (5 mm) still changes nothing that matters: < 1e-8 relative.
  const auto mixed = base_spec({straight(6.0), bend(), straight(3.0, 90.0), bend(), straight(3.0)});
  const auto a = run(mixed, 0.005), b = run(mixed, 0.0025);
  for (int i = 0; i < 2; ++i) EXPECT_LT(std::fabs(a.v_out[i] - b.v_out[i]) / b.v_out[i], 1e-8);
  EXPECT_LT(std::fabs(a.pressure_drop - b.pressure_drop) / b.pressure_drop, 1e-8);
}

TEST(Conveying, AirOnlyPressureDropIsDarcyWeisbach) {
  const double D = 0.053, q = 0.041, L = 7.3;
  for (int colebrook = 0; colebrook < 2; ++colebrook) {
    auto s = base_spec({straight(L)});
    s.gas.colebrook = colebrook;
    s.gas.roughness = 4.5e-5;
    const auto r = trace(s, Scenario{q, 0.0, D}).result;
    ASSERT_EQ(r.status, kMarchOk);
    const double rho = 101325.0 / (287.05 * 293.15);
    const double u = q / (0.25 * kPi * D * D);
    const double re = rho * u * D / s.gas.viscosity;
    double f = 0;
    if (!colebrook) {
      f = 0.3164 / std::pow(re, 0.25);  // Blasius (1913)
    } else {
      // Colebrook (1939) by Newton on g(x) = x + 2 log10(eps/3.7D + 2.51 x/Re), x = 1/sqrt(f).
      double x = 7.0;
      for (int it = 0; it < 50; ++it) {
        const double arg = 4.5e-5 / (3.7 * D) + 2.51 * x / re;
        const double g = x + 2.0 * std::log10(arg);
        const double dg = 1.0 + 2.0 / std::log(10.0) * (2.51 / re) / arg;
        x -= g / dg;
      }
      f = 1.0 / (x * x);
    }
    const double dp = f * L / D * 0.5 * rho * u * u;
    // Sum of n equal RK4 increments vs one product: round-off only.
    EXPECT_NEAR(r.pressure_drop / dp, 1.0, 1e-12) << (colebrook ? "colebrook" : "blasius");
  }
  // Bends add friction over their centre-line length plus their minor loss.
  auto s = base_spec({straight(2.0), bend(0.3, 0.2), straight(3.0)});
  const auto r = trace(s, Scenario{q, 0.0, D}).result;
  const double rho = 101325.0 / (287.05 * 293.15);
  const double u = q / (0.25 * kPi * D * D);
  const double f = 0.3164 / std::pow(rho * u * D / s.gas.viscosity, 0.25);
  const double dp = (f * (5.0 + 0.5 * kPi * 0.3) / D + 0.2) * 0.5 * rho * u * u;
  EXPECT_NEAR(r.pressure_drop / dp, 1.0, 1e-12);
  // Solids add to it.
  const auto rs = trace(s, Scenario{q, 0.61, D}).result;
  EXPECT_GT(rs.pressure_drop, 1.5 * dp);
}

TEST(Conveying, BendDeceleratesBySlidingAfterRestitution) {
  // No breakage: every class leaves the bend at v e exp(-mu theta) (90 deg impact) exactly.
  const auto s = base_spec({straight(3.0), bend()});
  const auto t = trace(s, Scenario{0.041, 0.61, 0.053});
  for (int i = 0; i < 2; ++i) {
    const double v_in = t.element(0, 3 + 2 + i);
    EXPECT_NEAR(t.element(1, 3 + 2 + i), v_in * 0.5 * std::exp(-0.4 * 0.5 * kPi), 1e-14 * v_in);
    EXPECT_NEAR(t.impact_v(1, i), v_in, 1e-14 * v_in);  // 90 deg: all of it is normal
  }
  // A 45 deg impact keeps the tangential part: sqrt(cos^2 + e^2 sin^2).
  auto s45 = base_spec({straight(3.0), bend()});
  s45.elements[1].impact_angle = 0.25 * kPi;
  const auto t45 = trace(s45, Scenario{0.041, 0.61, 0.053});
  const double v_in = t45.element(0, 4 + 1);
  EXPECT_NEAR(t45.element(1, 4 + 1), v_in * std::sqrt(0.5 + 0.25 * 0.5) * std::exp(-0.4 * 0.5 * kPi), 1e-13 * v_in);
}

TEST(Conveying, MassFlowConservedThroughBreakingBends) {
  auto s = base_spec({straight(5.0), bend(), straight(2.0), bend(), straight(2.0), bend(), straight(1.0)});
  s.diameters = {4.5e-3, 3.2e-3, 1.8e-3, 0.8e-3, 0.25e-3};
  s.inlet_fraction = {0.7, 0.0, 0.3, 0.0, 0.0};
  breakage::FragmentDistribution fd;
  fd.q = 0.3;
  fd.y_min = 5e-5;
  const auto classes = breakage::make_size_classes({5.2e-3, 3.9e-3, 2.6e-3, 1.3e-3, 0.5e-3, 0.0}, 0.25e-3, "t");
  s.breakage.n = 5;
  s.breakage.selection = {10.0, 0.004, 1.0};
  s.breakage.diameters = s.diameters;
  s.breakage.fragments = breakage::fragment_matrix(classes, fd);
  const auto r = trace(s, Scenario{0.041, 0.61, 0.053}).result;
  ASSERT_EQ(r.status, kMarchOk);
  EXPECT_GT(r.dust_fraction, 0.3);  // it does break
  EXPECT_LT(std::fabs(r.mass_out - r.mass_in) / r.mass_in, 1e-12);
}

TEST(Conveying, AirTooSlowForTheRiserStallsTheLine) {
  // 4.5 mm, 1600 kg/m3 particles fall at ~13 m/s: a riser at ~9 m/s air cannot lift them.
  const auto s = base_spec({straight(2.0), bend(), straight(5.0, 90.0)});
  const auto r = trace(s, Scenario{0.02, 0.61, 0.053}).result;
  EXPECT_EQ(r.status, kStalled);
  EXPECT_EQ(r.status_element, 2);
}

TEST(Conveying, IsothermalAirStopsAtChokingInsteadOfRecoveringPressure) {
  // 60 m/s into a long line at 1.25 bar: the expanding air reaches the isothermal limit
  // u = sqrt(R T) (~290 m/s). Up to there the pressure must fall monotonically; the march stops
  // with kChoked instead of continuing on the branch where dp/ds changes sign.
  auto s = base_spec({straight(6.0), bend(), straight(6.0), bend(), straight(30.0)});
  s.gas.isothermal = 1;
  s.gas.inlet_pressure = 125000.0;
  const double area = 0.25 * kPi * 0.053 * 0.053;
  const auto t = trace(s, Scenario{60.0 * area, 0.61, 0.053});
  ASSERT_EQ(t.result.status, kChoked);
  const double c2 = s.gas.gas_constant * s.gas.temperature;
  for (std::size_t k = 1; k < t.station.extent(0) && t.station(k, 2) > 0; ++k) {
    EXPECT_LE(t.station(k, 3), t.station(k - 1, 3) + 1e-9) << "pressure rises at station " << k;
    EXPECT_LT(t.station(k, 2) * t.station(k, 2), c2) << "air faster than sqrt(R T) at station " << k;
  }
  // The incompressible model has no such limit.
  s.gas.isothermal = 0;
  EXPECT_EQ(trace(s, Scenario{60.0 * area, 0.61, 0.053}).result.status, kMarchOk);
}

TEST(Conveying, SweepReproducesTheTracedMarch) {
  const auto s = base_spec({straight(6.0), bend(), straight(3.0, 90.0), bend(), straight(2.0)});
  const auto line = make_line_model<MemSpace>(s);
  std::vector<Scenario> sc;
  for (double q : {0.035, 0.041, 0.05})
    for (double m : {0.3, 0.61}) sc.push_back(Scenario{q, m, 0.053});
  const auto res = run_sweep(line, sc);
  ASSERT_EQ(res.size(), sc.size());
  for (std::size_t k = 0; k < sc.size(); ++k) {
    const auto t = run_traced(line, sc[k], count_stations(s)).result;
    EXPECT_EQ(res[k].status, kMarchOk);
    EXPECT_EQ(res[k].pressure_drop, t.pressure_drop);  // same code path, same arithmetic
    EXPECT_EQ(res[k].v_out[0], t.v_out[0]);
  }
}

TEST(Conveying, IsothermalAirOnlyPressureDropMatchesTheCompressibleDarcyLaw) {
  // Isothermal ideal gas with constant f (Re = G D/mu is constant): integrating
  // -dp/dx (1 - G^2 R T/p^2) = f G^2 R T/(2 D p) gives p1^2 - p2^2 = G^2 R T (f L/D + 2 ln(p1/p2)),
  // solved here for p2 by Newton. A long, fast, thin line makes the compressibility matter (~20 %).
  const double D = 0.03, q = 0.02, L = 60.0, R = 287.05, T = 293.15, p1 = 101325.0;
  auto s = base_spec({straight(L)});
  s.gas.isothermal = 1;
  const auto r = trace(s, Scenario{q, 0.0, D}).result;
  ASSERT_EQ(r.status, kMarchOk);
  const double area = 0.25 * kPi * D * D;
  const double G = p1 / (R * T) * q / area;
  const double f = 0.3164 / std::pow(G * D / s.gas.viscosity, 0.25);
  const double c = G * G * R * T;
  double p2 = 0.5 * p1;
  for (int it = 0; it < 60; ++it) {
    const double g = p1 * p1 - p2 * p2 - c * (f * L / D + 2.0 * std::log(p1 / p2));
    const double dg = -2.0 * p2 + 2.0 * c / p2;
    p2 -= g / dg;
  }
  const double dp = p1 - p2;
  const double dp_incompressible = f * L / D * 0.5 * (p1 / (R * T)) * std::pow(q / area, 2);
  EXPECT_GT(dp / dp_incompressible, 1.1);  // the test does see compressibility
  // RK4 at h = 5 mm on a smooth right-hand side: error far below 1e-9 relative.
  EXPECT_NEAR(r.pressure_drop / dp, 1.0, 1e-9);
}
