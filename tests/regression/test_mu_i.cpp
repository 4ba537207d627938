// SPDX-License-Identifier: BSD-3-Clause
// The mu(I) rheology (kernels/rheology.hpp) in the incompressible solver, through the CLI on
// cases/mu_i_inclined_plane.yaml: steady flow down an inclined plane against Bagnold's profile
// (the analytic solution of mu(I) for a uniform layer, GDR MiDi 2004; Jop, Forterre & Pouliquen
// 2006), converging under refinement, independent of the regularisation's cap and of the time
// step; below the friction angle the layer creeps as the regularisation's cap says. And the
// Coulomb friction of walls (FlowPatch::friction): a layer sliding on its bed, and one sticking.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cli_case.hpp"
#include "scratch.hpp"

namespace fs = std::filesystem;
using granflow::ProcessResult;

namespace {

const bool kScratch = (::testing::AddGlobalTestEnvironment(new granflow_test::ScratchCleanup("granflow_mu_i")), true);

constexpr double kH = 0.01, kD = 0.5e-3, kPhi = 0.6, kMuS = 0.38, kMu2 = 0.64, kI0 = 0.279, kG = 9.81;

struct Profile {
  nlohmann::json summary;
  std::vector<std::pair<double, double>> u;  // (y, u_x) at the cell centroids
};

Profile run_plane(const std::string& tag, double theta_deg, const std::vector<std::string>& sets) {
  const fs::path out = granflow_test::scratch_path("granflow_mu_i", tag);
  const double t = theta_deg * 3.14159265358979323846 / 180.0;
  std::ostringstream g;
  g.precision(17);
  g << "gravity_m_s2=[" << kG * std::sin(t) << "," << -kG * std::cos(t) << ",0]";
  std::vector<std::string> all{g.str()};
  all.insert(all.end(), sets.begin(), sets.end());
  const ProcessResult r = granflow_test::run_case(out, "mu_i_inclined_plane.yaml", all);
  EXPECT_TRUE(r.ok()) << r.output;
  Profile p;
  p.summary = granflow_test::read_summary(out);
  p.u = granflow_test::read_centreline(out, "u_x_vs_y");
  std::sort(p.u.begin(), p.u.end());
  return p;
}

// Bagnold's profile at 25 degrees.
double bagnold(double y, double theta_deg) {
  const double t = theta_deg * 3.14159265358979323846 / 180.0;
  const double I = kI0 * (std::tan(t) - kMuS) / (kMu2 - std::tan(t));
  return 2.0 / 3.0 * I / kD * std::sqrt(kPhi * kG * std::cos(t)) * (std::pow(kH, 1.5) - std::pow(kH - y, 1.5));
}

// The largest difference from Bagnold's profile over the cells, relative to its surface speed.
double error(const Profile& p) {
  double e = 0;
  for (const auto& [y, u] : p.u) e = std::max(e, std::fabs(u - bagnold(y, 25.0)));
  return e / bagnold(kH, 25.0);
}

double max_diff(const Profile& a, const Profile& b) {
  double e = 0;
  for (std::size_t i = 0; i < std::min(a.u.size(), b.u.size()); ++i) e = std::max(e, std::fabs(a.u[i].second - b.u[i].second));
  return e / bagnold(kH, 25.0);
}

}  // namespace

TEST(MuIRheology, InclinedPlaneReachesBagnoldsProfileAndConverges) {
  const Profile p10 = run_plane("n10", 25.0, {"mesh.cells=[1,10,1]"});
  const Profile p20 = run_plane("n20", 25.0, {});
  const Profile p40 = run_plane("n40", 25.0, {"mesh.cells=[1,40,1]"});
  const Profile p80 = run_plane("n80", 25.0, {"mesh.cells=[1,80,1]"});
  for (const Profile* p : {&p10, &p20, &p40, &p80}) {
    EXPECT_TRUE(p->summary["steady"].get<bool>()) << p->summary.dump();
    EXPECT_LT(p->summary["max_divergence_1_s"].get<double>(), 1e-8);
  }
  ASSERT_EQ(p10.u.size(), 10u);
  ASSERT_EQ(p80.u.size(), 80u);
  const double e10 = error(p10), e20 = error(p20), e40 = error(p40), e80 = error(p80);
  const std::string all =
      std::to_string(e10) + " " + std::to_string(e20) + " " + std::to_string(e40) + " " + std::to_string(e80);
  // Converging at order 1 or better per halving (measured 0.0167, 0.0045, 0.0020, 0.00079: orders
  // 1.9, 1.2, 1.35; 0.00028 on 160 cells, 1.5: the profile's derivative has a square-root
  // singularity at the surface, where the largest error sits) and within 0.2 % of the surface
  // speed on 80 cells.
  EXPECT_LT(e20, 0.5 * e10) << all;
  EXPECT_LT(e40, 0.5 * e20) << all;
  EXPECT_LT(e80, 0.5 * e40) << all;
  EXPECT_LT(e80, 0.002) << all;
  // Below the top tenth of the layer the profile is within 0.25 % on 40 cells (measured 0.114 %;
  // 0.44 % on 20, 0.032 % on 80).
  double bulk = 0;
  for (const auto& [y, u] : p40.u)
    if (y < 0.9 * kH) bulk = std::max(bulk, std::fabs(u - bagnold(y, 25.0)) / bagnold(kH, 25.0));
  EXPECT_LT(bulk, 0.0025);
}

TEST(MuIRheology, TheCapAndTheTimeStepDoNotChangeTheFlow) {
  const Profile base = run_plane("base", 25.0, {});
  // The regularisation's cap ten times higher (issue 19: < 2 %).
  const Profile cap = run_plane("cap", 25.0, {"fluid.mu_i.eta_max_m2_s=1.0"});
  EXPECT_LT(max_diff(base, cap), 0.02);
  // At CFL 0.9 the run stays bounded and reaches the same steady state.
  const Profile fast = run_plane("cfl09", 25.0, {"time.cfl=0.9"});
  EXPECT_TRUE(fast.summary["steady"].get<bool>()) << fast.summary.dump();
  EXPECT_LT(max_diff(base, fast), 0.01);
}

TEST(MuIRheology, BelowTheFrictionAngleTheLayerOnlyCreeps) {
  // 18 degrees: tan = 0.325 < mu_s. Where the stress stays below mu_s p the capped viscosity is the
  // whole viscosity: the layer creeps as a Newtonian one of viscosity eta_max,
  // u(y) = g sin(theta) (h y - y^2 / 2) / eta_max (1.5e-3 m/s at the surface for eta_max =
  // 0.1 m^2/s), so ten times the cap gives a tenth of the speed. It needs the viscosity iterated
  // within the step: lagged by a step it relaxed slowly and not monotonically (0.011, 0.014 and
  // 0.0057 m/s at 1, 3 and 30 s).
  const double t = 18.0 * 3.14159265358979323846 / 180.0;
  for (const double cap : {0.1, 1.0}) {
    const Profile p = run_plane("creep" + std::to_string(static_cast<int>(cap * 10)), 18.0,
                                {"time.end_s=1", "time.steady_tolerance=0",
                                 "fluid.mu_i.eta_max_m2_s=" + std::to_string(cap)});
    for (const auto& [y, u] : p.u) {
      const double creep = kG * std::sin(t) * (kH * y - 0.5 * y * y) / cap;
      EXPECT_NEAR(u / creep, 1.0, 0.05) << "y = " << y << ", eta_max = " << cap;
    }
  }
}

// Coulomb friction on the bed (boundaries.ymin: {type: wall, mu_w}). Below the bulk's friction
// (mu_w = 0.2 < mu_s) the layer slides as a plug, and its momentum balance per unit bed area,
// rho h dU/dt = rho g h (sin(theta) - mu_w cos(theta)), holds whatever the bulk does: the mean
// velocity is g (sin - mu_w cos) t exactly (the bed's pressure carried to the wall face; from the
// cell's own it would be 1/(2N) short; from p = 0 at the start, 2 % fast after 0.2 s). Inside, the
// stress ratio stays mu_w < mu_s, so the bulk shears only at the cap: the profile spreads by
// rho g mu_w cos(theta) h^2 / (2 eta_max) = 8.9e-4 m/s.
TEST(WallFriction, ALayerSlidingOnACoulombBedAcceleratesAtGTimesSinMinusMuCos) {
  const double t = 25.0 * 3.14159265358979323846 / 180.0, mu_w = 0.2, end = 0.2;
  const double mean_exact = kG * (std::sin(t) - mu_w * std::cos(t)) * end;
  std::vector<double> means;
  for (const int n : {10, 40}) {
    const Profile p = run_plane("slide" + std::to_string(n), 25.0,
                                {"mesh.cells=[1," + std::to_string(n) + ",1]", "boundaries.ymin={type: wall, mu_w: 0.2}",
                                 "time.end_s=0.2", "time.steady_tolerance=0"});
    ASSERT_EQ(p.u.size(), static_cast<std::size_t>(n));
    double mean = 0, lo = 1e300, hi = -1e300;
    for (const auto& [y, u] : p.u) {
      mean += u / n;
      lo = std::min(lo, u);
      hi = std::max(hi, u);
    }
    // Measured 5.7e-6 on both meshes; the spread 8.0e-4 (10 cells) and 8.7e-4 (40).
    EXPECT_NEAR(mean / mean_exact, 1.0, 1e-4) << n << " cells";
    EXPECT_GT(hi - lo, 4e-4) << n << " cells";
    EXPECT_LT(hi - lo, 1.5e-3) << n << " cells";
    // The bed slips at the bottom cell's speed (the plug's).
    EXPECT_NEAR(p.summary["wall_slip_speed_max_m_s"].get<double>(), lo, 1e-3 * mean) << p.summary.dump();
    means.push_back(mean);
  }
  EXPECT_NEAR(means[0], means[1], 1e-5 * mean_exact);
}

// Above the bulk's stress ratio at the bed (mu_w = 0.6 > tan 25 deg) the bed sticks: its no-slip
// traction stays below the Coulomb bound everywhere, so the flow is the no-slip one (Bagnold's
// profile, the case) to round-off, and nothing slips. The angle key is the same law.
TEST(WallFriction, AboveTheStressRatioTheBedSticksAsNoSlipWould) {
  const Profile noslip = run_plane("noslip", 25.0, {});
  const Profile stick = run_plane("stick", 25.0, {"boundaries.ymin={type: wall, mu_w: 0.6}"});
  ASSERT_EQ(stick.u.size(), noslip.u.size());
  EXPECT_TRUE(stick.summary["steady"].get<bool>()) << stick.summary.dump();
  EXPECT_LT(max_diff(noslip, stick), 1e-12);
  EXPECT_EQ(stick.summary["wall_slip_speed_max_m_s"].get<double>(), 0.0);
  EXPECT_FALSE(noslip.summary.contains("wall_slip_speed_max_m_s"));
  // tan(11.3099 deg) = 0.2: the sliding layer again, through the angle.
  const Profile a = run_plane("angle", 25.0,
                              {"boundaries.ymin={type: wall, wall_friction_angle_deg: 11.309932474020215}",
                               "time.end_s=0.2", "time.steady_tolerance=0"});
  const Profile m = run_plane("mu", 25.0, {"boundaries.ymin={type: wall, mu_w: 0.2}", "time.end_s=0.2", "time.steady_tolerance=0"});
  EXPECT_LT(max_diff(a, m), 1e-9);
  EXPECT_GT(a.summary["wall_slip_speed_max_m_s"].get<double>(), 0.4);
}

TEST(MuIRheology, TheTransposeStabilisationLeavesTheSteadyProfile) {
  // mu_i.transpose_stabilisation theta: the interior viscous conductances (1 + theta) times
  // eta's, theta times eta's operator on u^n taken back explicitly. At a steady state u* = u^n
  // and the two cancel, so the profile is theta = 0's to the steady tolerance; a stabilisation
  // whose explicit part did not match its implicit one (the walls' conductances scaled too, say)
  // would change the wall's shear and the whole profile.
  const Profile base = run_plane("theta0", 25.0, {});
  const Profile one = run_plane("theta1", 25.0, {"fluid.mu_i.transpose_stabilisation=1"});
  for (const Profile* p : {&base, &one}) EXPECT_TRUE(p->summary["steady"].get<bool>()) << p->summary.dump();
  ASSERT_EQ(one.u.size(), base.u.size());
  // Measured 3.8e-7 of the surface speed. (theta = 3 is not steady by the case's end: the damping
  // slows the approach.)
  EXPECT_LT(max_diff(base, one), 1e-5);
}
