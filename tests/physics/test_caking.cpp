// SPDX-License-Identifier: BSD-3-Clause
// bag_storage physics: water and energy conservation over 24 h (also at dt = 1 h and on a 2D
// cross-section), equilibrium stays at equilibrium (with and without bridge liquid), time-step
// convergence from 1 s to 1 h without NaN/negative moisture/supersaturation, and the guards.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "core/generators.hpp"
#include "io/case.hpp"
#include "io/output.hpp"
#include "models/caking/bag_model.hpp"
#include "scenes/scene.hpp"

using namespace granflow;

namespace {

const std::string paper_case = std::string(GRANFLOW_CASES) + "/paper_bag.yaml";

struct Row {
  double x, dist, temp_c, moist_pct, liquid_pct, rh, sigma;
  std::string region;
};

struct BagRun {
  Json summary;
  std::map<double, std::vector<Row>> profiles;  // by time
};

BagRun run_case(const std::vector<std::string>& overrides, const std::string& tag) {
  auto cf = CaseFile::load(paper_case, overrides);
  auto scene = make_scene(cf->root());
  cf->check_unknown_keys();
  const std::string out = ::testing::TempDir() + "granflow_bag_" + tag + "_" + std::to_string(::getpid());
  prepare_output_dir(out, true);
  RunContext ctx{out, cf->resolved_yaml(), false};
  BagRun r;
  r.summary = scene->run(ctx);
  std::ifstream in(join_path(out, "profiles.csv"));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    for (std::string f; std::getline(ss, f, ',');) c.push_back(f);
    Row w{std::stod(c[2]), std::stod(c[5]), std::stod(c[7]), std::stod(c[8]), std::stod(c[10]), std::stod(c[11]),
          std::stod(c[14]), c[6]};
    r.profiles[std::stod(c[0])].push_back(w);
  }
  return r;
}

// A coarse strip for the many-run tests: 2 wall cells, 30 graded bulk cells.
const std::vector<std::string> coarse{"mesh.wall_cells=2", "mesh.bulk_cells=30", "mesh.first_bulk_cell_m=0.004"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace

// Closed bag: total water (vapour + adsorbed + bridge liquid) to 1e-10 relative; energy
// (sensible + latent of the vapour) against the time integral of the boundary heat flow, relative
// to the gross heat exchanged. Both are round-off by construction (state formed from the exact
// discrete flux balance), so 1e-10 has several decades of margin but fails for any leak.
TEST(Caking, WaterAndEnergyConservedOver24h) {
  const BagRun r = run_case({"outputs.times_s=[0, 43200, 86400]", "outputs.fields_hdf5=false"}, "conserve");
  EXPECT_LT(r.summary["water_balance_rel_error"].get<double>(), 1e-10);
  EXPECT_LT(r.summary["energy_balance_rel_error"].get<double>(), 1e-10);
  EXPECT_GT(std::fabs(r.summary["boundary_heat_in_j"].get<double>()), 1e4) << "the cycle exchanges heat";
  EXPECT_GT(r.summary["max_cells_with_bridge_liquid"].get<long>(), 0) << "the condensation path ran";
  EXPECT_EQ(r.summary["mass_balance_rel_error"].get<double>(), r.summary["water_balance_rel_error"].get<double>());
}

TEST(Caking, ConservationAtOneHourStepsAndFixedSineAmbient) {
  const BagRun r = run_case(with(coarse, {"time.dt_s=3600",
                                       "boundaries.xmin={heat: fixed, ambient: {type: sine, mean_c: 25, amplitude_c: 15}}",
                                       "outputs.times_s=[86400]", "outputs.fields_hdf5=false"}),
                         "conserve_dt3600");
  EXPECT_LT(r.summary["water_balance_rel_error"].get<double>(), 1e-10);
  EXPECT_LT(r.summary["energy_balance_rel_error"].get<double>(), 1e-10);
  EXPECT_GT(r.summary["min_moisture_percent"].get<double>(), 0.0);
}

// The same code on box meshes: (1) a 2D box 120 x 3 with uniform 5 mm cells, wall along xmin,
// must reproduce the uniform strip of the same cells (y faces carry no flux): same maximum
// strength and centre temperature to 1e-9 relative; (2) a 2D quarter cross-section of a square
// bag with walls on xmin and ymin (10 mm cells, so a one-cell 10 mm wall) conserves water and
// energy and cakes hardest within the thermally active layer, 0.15 m of a wall (deeper than the
// strip's 0.05 m because the corner is heated from two sides).
TEST(Caking, BoxMeshesRunTheSameCode) {
  const std::vector<std::string> common{"time.dt_s=600", "outputs.times_s=[86400]", "outputs.fields_hdf5=false"};
  const BagRun strip = run_case(with(common, {"mesh={type: strip, wall_cells: 1, bulk_cells: 119, bulk_grading: uniform}"}),
                                "strip_uniform");
  const BagRun box = run_case(with(common, {"mesh={type: box, cells: [120, 3, 1], lower: [0, 0, 0], upper: [0.6, 0.015, 0.01]}",
                                            "geometry.wall_patches=xmin",
                                            "boundaries={xmin: {heat: film, ambient: {type: square, high_c: 40, low_c: 10}}}"}),
                              "box_line");
  EXPECT_EQ(box.summary["cells"].get<long>(), 360);
  const double s1 = strip.summary["max_caking_strength_pa"].get<double>();
  const double s2 = box.summary["max_caking_strength_pa"].get<double>();
  EXPECT_NEAR(s2, s1, 1e-9 * s1);
  EXPECT_NEAR(box.summary["max_caking_strength_position_m"].get<double>(),
              strip.summary["max_caking_strength_position_m"].get<double>(), 1e-12);
  EXPECT_NEAR(box.summary["centre_temperature_change_k"].get<double>(),
              strip.summary["centre_temperature_change_k"].get<double>(), 1e-9);

  const BagRun q = run_case(
      with(common, {"mesh={type: box, cells: [60, 60, 1], lower: [0, 0, 0], upper: [0.6, 0.6, 0.01]}",
                    "geometry.wall_patches=xmin,ymin", "geometry.wall_thickness_m=0.01",
                    "boundaries={xmin: {heat: film, ambient: {type: square, high_c: 40, low_c: 10}},"
                    " ymin: {heat: film, ambient: {type: square, high_c: 40, low_c: 10}}}"}),
      "box2d");
  EXPECT_EQ(q.summary["cells"].get<long>(), 3600);
  EXPECT_LT(q.summary["water_balance_rel_error"].get<double>(), 1e-10);
  EXPECT_LT(q.summary["energy_balance_rel_error"].get<double>(), 1e-10);
  EXPECT_LT(q.summary["max_caking_strength_position_m"].get<double>(), 0.15);
  EXPECT_LT(q.summary["centre_temperature_change_k"].get<double>(), 0.5);
}

// Constant ambient at the initial temperature: nothing may move. The isotherm inverse is exact
// to ~1e-16, so moisture must stay within 1e-12 % of 0.068 % and temperature within 1e-9 K;
// strength comes only from round-off losses (neck ~ loss^(1/4), so 1e-3 Pa allows losses ~1e-20).
TEST(Caking, EquilibriumStaysAtEquilibrium) {
  for (const std::string& x0 : {std::string("0.068"), std::string("0.2")}) {  // 0.2 %: with bridge liquid
    const BagRun r = run_case(with(coarse, {"boundaries.xmin.ambient={type: constant, temperature_c: 18}",
                                         "initial.moisture_percent=" + x0, "time.dt_s=600",
                                         "outputs.times_s=[86400]", "outputs.fields_hdf5=false"}),
                           "equilibrium_" + x0);
    const double m0 = std::stod(x0);
    EXPECT_NEAR(r.summary["min_moisture_percent"].get<double>(), m0, 1e-12);
    EXPECT_NEAR(r.summary["max_moisture_percent"].get<double>(), m0, 1e-12);
    EXPECT_LT(r.summary["max_caking_strength_pa"].get<double>(), 1e-3);
    EXPECT_LT(r.summary["centre_temperature_change_k"].get<double>(), 1e-9);
    for (const Row& w : r.profiles.at(86400.0)) EXPECT_NEAR(w.temp_c, 18.0, 1e-9);
    if (x0 == "0.2") {
      EXPECT_GT(r.summary["final_bridge_liquid_kg"].get<double>(), 0.0);
      for (const Row& w : r.profiles.at(86400.0)) {
        if (w.region == "bulk") {
          EXPECT_NEAR(w.rh, 0.85, 1e-9) << "pinned at the deliquescence activity";
        }
      }
    }
  }
}

// dt from 1 s to 1 h over a 4 h cycle (2 h at 40 C, 2 h at 10 C): every run succeeds (the guards
// would throw on NaN, negative moisture or RH > 1 without condensation), and the final profiles
// converge to the 1 s run at first order (backward Euler): errors fall monotonically with dt and
// the 600 s -> 60 s ratio lies between 0.04 and 0.25 (0.1 for exact first order).
TEST(Caking, TimeStepConvergenceFromOneSecondToOneHour) {
  const std::vector<double> dts{1, 10, 60, 600, 3600};
  std::vector<std::vector<Row>> prof;
  for (double dt : dts) {
    std::ostringstream d;
    d << "time.dt_s=" << dt;
    const BagRun r = run_case(with(coarse, {d.str(), "time.end_s=14400", "boundaries.xmin.ambient.period_s=14400",
                                         "outputs.times_s=[14400]", "outputs.fields_hdf5=false"}),
                           "dt" + std::to_string(static_cast<int>(dt)));
    EXPECT_GT(r.summary["min_moisture_percent"].get<double>(), 0.0);
    EXPECT_LT(r.summary["water_balance_rel_error"].get<double>(), 1e-10);
    prof.push_back(r.profiles.at(14400.0));
  }
  std::vector<double> et, em;
  for (std::size_t k = 1; k < dts.size(); ++k) {
    double a = 0, b = 0;
    for (std::size_t i = 0; i < prof[0].size(); ++i) {
      a = std::max(a, std::fabs(prof[k][i].temp_c - prof[0][i].temp_c));
      b = std::max(b, std::fabs(prof[k][i].moist_pct - prof[0][i].moist_pct));
    }
    et.push_back(a);
    em.push_back(b);
    std::printf("dt = %6.0f s: max |dT| = %.3e K, max |dX| = %.3e %%\n", dts[k], a, b);
  }
  for (std::size_t k = 1; k < et.size(); ++k) {
    EXPECT_LT(et[k - 1], et[k]) << "temperature error must grow with dt";
    EXPECT_LT(em[k - 1], em[k]) << "moisture error must grow with dt";
  }
  const double rt = et[1] / et[2], rm = em[1] / em[2];
  EXPECT_GT(rt, 0.04);
  EXPECT_LT(rt, 0.25);
  EXPECT_GT(rm, 0.04);
  EXPECT_LT(rm, 0.25);
  EXPECT_LT(et[1], 0.05) << "60 s steps are accurate to a few hundredths of a kelvin";
}

// The state guard names the field, cell, position and time; a failed linear solve names the
// field, residual and iteration count.
TEST(Caking, GuardsNameFieldCellPositionAndTime) {
  using namespace granflow::caking;
  const Mesh m = build_mesh(line_source(10, 0.0, 0.1, 1.0));
  BagSettings s;
  RegionProps bulk;
  bulk.voidage = 0.44;
  bulk.solid_density = 1588;
  bulk.conductivity = 0.13;
  bulk.heat_capacity = 1.1e6;
  s.regions = {bulk};
  BagModel model(m, s);
  model.initialise_equilibrium(291.15, 6.8e-4);
  model.step(0.0, 60.0);
  ScalarField X = model.adsorbed();  // a View handle: writes reach the model's state
  Kokkos::deep_copy(Kokkos::subview(X, 3), std::nan(""));
  try {
    model.step(60.0, 60.0);
    FAIL() << "expected NumericalError";
  } catch (const NumericalError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("cell 3"), std::string::npos) << w;
    EXPECT_NE(w.find("0.035"), std::string::npos) << "position of cell 3: " << w;
    EXPECT_NE(w.find("t = 60 s"), std::string::npos) << w;
    EXPECT_TRUE(w.find("not finite") != std::string::npos || w.find("NaN") != std::string::npos) << w;
  }
  EXPECT_THROW(run_case(with(coarse, {"solver.max_iterations=1", "time.end_s=600", "outputs.times_s=[600]",
                                      "outputs.fields_hdf5=false"}),
                        "solver_fail"),
               NumericalError);
}

namespace {

// One closed, adiabatic cell of the default bed (sugar.yaml isotherm), at 18 C.
struct OneCell {
  Mesh mesh = build_mesh(line_source(1, 0.0, 0.01, 1.0));
  caking::BagSettings settings() const {
    caking::BagSettings s;
    caking::RegionProps bulk;
    bulk.voidage = 0.44;
    bulk.solid_density = 1588;
    bulk.conductivity = 0.13;
    bulk.heat_capacity = 0.56 * 1588 * 1240;
    s.regions = {bulk};
    caking::GabIsotherm& g = s.moisture.isotherm;
    g.monolayer = 2e-4;
    g.c_ref = 5;
    g.c_enthalpy = 5000;
    g.k_ref = 0.95;
    g.k_enthalpy = 500;
    s.moisture.sorption_rate = 1e-3;
    s.max_step_halvings = 0;  // the update itself, no retries
    return s;
  }
};

double at0(const ScalarField& f) {
  double v = 0;
  Kokkos::deep_copy(v, Kokkos::subview(f, 0));
  return v;
}

}  // namespace

// The sorption exchange in isolation at k_m dt = 1000 (dt = 1e6 s): one cell whose solids are far
// from the isotherm, dry solids under humid air (the vapour can give them only ~1 % of what they
// would take: along the tangent of the convex branch the step would end with X < 0, or the vapour
// below 0; the test fails so without the positivity limiter) and wet solids under dry air (bridge
// liquid forms at a_c). Each step must keep X, rho_v >= 0, conserve the cell's water to 1e-12 and
// approach the isotherm from one side without overshooting it; after a few steps X = X_eq(a_w, T).
TEST(Caking, SorptionUpdateAtAHugeStepRelaxesToTheIsothermWithoutOvershoot) {
  using namespace granflow::caking;
  const OneCell c;
  for (const double x_start : {1e-7, 5e-3}) {
    BagSettings s = c.settings();
    // Passes to convergence: each re-linearises at the latest iterate (Newton on the sorption
    // law). With 3 passes the dry case still ends its first step 1 % of the initial gap beyond
    // the isotherm (the tangent of the convex branch overshoots; X stays positive); the converged
    // backward-Euler step, X = (X^n + k_m dt X_eq)/(1 + k_m dt), cannot.
    s.picard_passes = 6;
    BagModel model(c.mesh, s);
    model.initialise_equilibrium(291.15, 6.8e-4);  // a_w ~ 0.77
    ScalarField X = model.adsorbed();
    Kokkos::deep_copy(X, x_start);
    if (x_start > 1e-3) Kokkos::deep_copy(model.vapour_density(), 1e-5);  // a_w ~ 6e-4
    const double w0 = model.diagnostics().water_total;
    const GabIsotherm& iso = s.moisture.isotherm;
    auto gap = [&] {  // X - X_eq at the current vapour and temperature
      const double T = at0(model.temperature());
      return at0(model.adsorbed()) - iso.x_eq(at0(model.vapour_density()) / saturation_vapour_density(T), T);
    };
    const double g0 = gap();
    ASSERT_NE(g0, 0.0);
    double g = g0;
    for (int k = 0; k < 6; ++k) {
      ASSERT_NO_THROW(model.step(k * 1e6, 1e6)) << "x_start " << x_start << ", step " << k;
      const BagDiagnostics d = model.diagnostics();
      EXPECT_GE(at0(model.adsorbed()), 0.0);
      EXPECT_GE(at0(model.vapour_density()), 0.0);
      EXPECT_NEAR(d.water_total, w0, 1e-12 * w0) << "step " << k;
      const double gk = gap();
      EXPECT_GE(gk * g0, -1e-9 * g0 * g0) << "overshoot past the isotherm at step " << k << ": " << gk << " vs " << g0;
      EXPECT_LE(std::fabs(gk), std::fabs(g) * (1 + 1e-9)) << "moved away from the isotherm at step " << k;
      g = gk;
    }
    EXPECT_LT(std::fabs(g), 1e-6 * std::fabs(g0)) << "x_start " << x_start << ": X - X_eq = " << g;
    EXPECT_LE(at0(model.vapour_density()) / saturation_vapour_density(at0(model.temperature())), 0.85 + 1e-9);
  }
}

// Small meshes step on SmallExecSpace (Kokkos::Serial in an OpenMP build, BagSettings::
// serial_below_cells): that path must be the ExecSpace path, kernel for kernel. A 40-cell strip
// with a film boundary at 40 C (moisture moves, bridge liquid forms) is stepped both ways for 12 h
// of 10-min steps; every field agrees to round-off (the two spaces may sum CG dot products in a
// different order). In a build where SmallExecSpace is ExecSpace both models take the same path.
TEST(Caking, SmallMeshHostPathMatchesTheDefaultSpace) {
  using namespace granflow::caking;
  const Mesh m = build_mesh(line_source(40, 0.0, 0.4, 1.0));
  BagSettings s;
  RegionProps bulk;
  bulk.voidage = 0.44;
  bulk.solid_density = 1588;
  bulk.conductivity = 0.13;
  bulk.heat_capacity = 1.1e6;
  s.regions = {bulk};
  HeatBC film;
  film.patch = "xmin";
  film.kind = HeatBCKind::Film;
  film.ambient.value_c = 40;
  s.heat_bcs = {film};
  BagSettings s_default = s;
  s_default.serial_below_cells = 0;
  BagModel small(m, s), dflt(m, s_default);
  EXPECT_EQ(small.runs_small(), GRANFLOW_HAS_SMALL_EXEC_SPACE != 0);
  EXPECT_FALSE(dflt.runs_small());
  small.initialise_equilibrium(291.15, 6.8e-4);
  dflt.initialise_equilibrium(291.15, 6.8e-4);
  for (int k = 0; k < 72; ++k) {
    small.step(600.0 * k, 600.0);
    dflt.step(600.0 * k, 600.0);
  }
  auto host = [](const ScalarField& f) { return Kokkos::create_mirror_view_and_copy(HostMemSpace(), f); };
  const std::vector<std::pair<const char*, const ScalarField*>> fields{
      {"T", &small.temperature()},   {"rho_v", &small.vapour_density()}, {"X", &small.adsorbed()},
      {"W", &small.liquid()},        {"strength", &small.strength()},    {"mdot", &small.exchange_rate()}};
  const std::vector<const ScalarField*> other{&dflt.temperature(), &dflt.vapour_density(), &dflt.adsorbed(),
                                              &dflt.liquid(),      &dflt.strength(),       &dflt.exchange_rate()};
  for (std::size_t k = 0; k < fields.size(); ++k) {
    const auto a = host(*fields[k].second), b = host(*other[k]);
    double scale = 0;
    for (Index i = 0; i < m.n_owned; ++i) scale = std::max(scale, std::fabs(b(i)));
    for (Index i = 0; i < m.n_owned; ++i)
      EXPECT_NEAR(a(i), b(i), 1e-9 * scale + 1e-300) << fields[k].first << " in cell " << i;
  }
  // The film heated the strip: the comparison is not between two states at rest.
  EXPECT_GT(host(dflt.temperature())(0), 291.15 + 1.0);
}
