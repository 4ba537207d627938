// SPDX-License-Identifier: BSD-3-Clause
// The paper's conveyor case (Christakis et al. §3.2) run through the scene factory: > 90 % dust at the outlet,
// particles slower than the air in every straight, straights shorter than the acceleration
// length, solids mass flow conserved to 1e-12, outputs written; and the case's input errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "io/case.hpp"
#include "scenes/pneumatic_conveyor.hpp"
#include "scenes/scene.hpp"

using namespace granflow;
namespace fs = std::filesystem;

namespace {

const std::string kCase = std::string(GRANFLOW_CASES) + "/paper_conveyor.yaml";

struct Run {
  Json summary;
  std::string dir;
};

Run run_case(const std::vector<std::string>& overrides, const std::string& tag) {
  auto cf = CaseFile::load(kCase, overrides);
  auto scene = make_scene(cf->root());  // through the registry, as the CLI does
  EXPECT_EQ(scene->name(), "pneumatic_conveyor");
  cf->check_unknown_keys();
  const std::string dir = (fs::temp_directory_path() / ("gf_conveyor_" + tag + "_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  fs::create_directories(dir);
  RunContext ctx;
  ctx.out_dir = dir;
  ctx.progress = false;
  return {scene->run(ctx), dir};
}

int csv_rows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  int n = -1;  // header
  while (std::getline(in, line))
    if (!line.empty()) ++n;
  return n;
}

std::string input_error(const std::vector<std::string>& overrides) {
  try {
    run_case(overrides, "bad");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(PaperConveyor, MostOfTheOutletIsDustAndMassIsConserved) {
  const auto r = run_case({}, "paper");
  const Json& s = r.summary;
  // Paper §3.2: "more than 90 % of the total mass at the outlet ... in the fine dust region".
  EXPECT_GT(s["dust_fraction_outlet"].get<double>(), 0.90);
  // Total solids mass flow: breakage columns sum to 1 to round-off, 5 bends -> ~1e-16.
  EXPECT_LT(s["mass_balance_rel_error"].get<double>(), 1e-12);
  double sum = 0;
  for (const auto& f : s["outlet_mass_fraction_by_class"]) sum += f.get<double>();
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_EQ(s["population_balance_check_abs_error"].get<double>(), 0.0);  // same arithmetic, same order
  // Inlet air velocity 0.041 m3/s in a 0.053 m bore: 18.58 m/s (paper: 18.6 m/s).
  EXPECT_NEAR(s["air_velocity_inlet_m_s"].get<double>(), 0.041 / (0.25 * M_PI * 0.053 * 0.053), 1e-12);
  // A dilute-phase line of ~20 m at loading ~12 drops ~1e4 Pa; air alone would drop ~1.6e3 Pa.
  EXPECT_GT(s["pressure_drop_pa"].get<double>(), 5e3);
  EXPECT_LT(s["pressure_drop_pa"].get<double>(), 5e4);
  EXPECT_EQ(s["cells"].get<int>(), 11);
  EXPECT_GT(s["steps"].get<int>(), 0);
}

TEST(PaperConveyor, ParticlesStaySlowerThanTheAirAndStraightsAreShort) {
  const auto r = run_case({}, "paper_v");
  const Json& s = r.summary;
  EXPECT_LT(s["max_particle_to_air_velocity_ratio"].get<double>(), 1.0);
  for (const auto& e : s["elements"]) {
    const double u = e["air_velocity_m_s"].get<double>();
    for (const auto& v : e["particle_velocity_out_m_s"]) EXPECT_LT(v.get<double>(), u) << e.dump();
    if (e["type"] == "straight" && e["index"].get<int>() > 0) {
      // Not yet at equilibrium at the end of any straight after a bend (coarsest class).
      EXPECT_LT(e["velocity_to_equilibrium_ratio_out"][0].get<double>(), 0.95) << e.dump();
    }
  }
  EXPECT_LT(s["longest_straight_after_bend_m"].get<double>(), s["acceleration_length_m"].get<double>());
  // Every station of the profile, every class: below the air.
  std::ifstream in(r.dir + "/line_profile.csv");
  std::string line;
  std::getline(in, line);
  int rows = 0;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
    ASSERT_EQ(c.size(), 11u);
    const double u = std::stod(c[3]);
    for (int i = 0; i < 5; ++i) EXPECT_LT(std::stod(c[5 + i]), u);
    ++rows;
  }
  EXPECT_EQ(rows, s["stations"].get<int>());
}

TEST(PaperConveyor, WritesTablesAndTheSweep) {
  const auto r = run_case({}, "paper_out");
  EXPECT_EQ(csv_rows(r.dir + "/psd_after_elements.csv"), 12);  // inlet + 11 elements
  EXPECT_EQ(csv_rows(r.dir + "/sweep.csv"), 32);                // 8 air flows x 4 solids rates
  EXPECT_EQ(r.summary["sweep"]["scenarios"].get<int>(), 32);
  // The least-dust scenario that still conveys above saltation runs at less air than the paper.
  EXPECT_LT(r.summary["sweep"]["least_dust_above_saltation"]["air_volumetric_flow_m3_s"].get<double>(), 0.041);
  EXPECT_LT(r.summary["sweep"]["least_dust_above_saltation"]["dust_fraction_outlet"].get<double>(),
            r.summary["dust_fraction_outlet"].get<double>());
}

TEST(PaperConveyor, BadInputNamesTheKeyAndRange) {
  // Impact velocity above the table without extrapolation (air at 91 m/s).
  std::string w = input_error({"air.volumetric_flow_m3_s=0.2"});
  EXPECT_NE(w.find("breakage.impact_table.file"), std::string::npos) << w;
  EXPECT_NE(w.find("outside the breakage table's range"), std::string::npos) << w;
  // Negative diameter.
  w = input_error({"pipe.diameter_m=-0.05"});
  EXPECT_NE(w.find("pipe.diameter_m"), std::string::npos) << w;
  EXPECT_NE(w.find("(0, 2]"), std::string::npos) << w;
  // Inlet fractions not summing to 1.
  w = input_error({"solids.inlet_mass_fractions=[0.7, 0.0, 0.2, 0.0, 0.0]"});
  EXPECT_NE(w.find("solids.inlet_mass_fractions"), std::string::npos) << w;
  EXPECT_NE(w.find("sum to 1"), std::string::npos) << w;
  // Unknown key, with a hint.
  w = input_error({"solids.restitutoin=0.4"});
  EXPECT_NE(w.find("restitution"), std::string::npos) << w;
}

TEST(PaperConveyor, OtherBreakageModelsRunThroughTheScene) {
  // Vogel-Peukert with the parameters the illustrative table was generated from: close to the
  // table-regressed result (same physics; the table adds +/-3 % scatter and rounding).
  const auto vp = run_case({"breakage.model=vogel_peukert", "breakage.impact_table=null",
                            "breakage.vogel_peukert={f_mat_kg_j_m: 12.0, x_w_min_j_m_kg: 0.004, "
                            "fragments: {form: vogel_peukert, q: 0.25, y_min_m: 5.0e-5}}",
                            "sweep=null"},
                           "vp");
  const auto tab = run_case({"sweep=null"}, "tab");
  EXPECT_LT(vp.summary["mass_balance_rel_error"].get<double>(), 1e-12);
  EXPECT_NEAR(vp.summary["dust_fraction_outlet"].get<double>(), tab.summary["dust_fraction_outlet"].get<double>(), 0.02);
  // A matrix given directly: identity at 0 m/s and a fixed matrix at 40 m/s.
  const auto mx = run_case({"breakage.model=matrix", "breakage.impact_table=null",
                            "breakage.matrix={nodes: [{velocity_m_s: 0, entries: [1,0,0,0,0, 0,1,0,0,0, 0,0,1,0,0, "
                            "0,0,0,1,0, 0,0,0,0,1]}, {velocity_m_s: 40, entries: [0.5,0,0,0,0, 0.1,0.6,0,0,0, "
                            "0.1,0.1,0.7,0,0, 0.1,0.1,0.1,0.8,0, 0.2,0.2,0.2,0.2,1]}]}",
                            "sweep=null"},
                           "mx");
  EXPECT_LT(mx.summary["mass_balance_rel_error"].get<double>(), 1e-12);
  EXPECT_GT(mx.summary["dust_fraction_outlet"].get<double>(), 0.0);
  EXPECT_LT(mx.summary["dust_fraction_outlet"].get<double>(), tab.summary["dust_fraction_outlet"].get<double>());
  // A block for a model that is not chosen is refused.
  const std::string w = input_error({"breakage.model=vogel_peukert"});
  EXPECT_NE(w.find("breakage.impact_table"), std::string::npos) << w;
}

TEST(PaperConveyor, WarnsBelowTheRizkSaltationVelocity) {
  // 13.6 m/s air with 1.2 kg/s (loading ~27): below Rizk's saltation velocity (~15.4 m/s).
  const auto r = run_case({"air.volumetric_flow_m3_s=0.03", "solids.mass_flow_kg_s=1.2", "sweep=null"}, "salt");
  EXPECT_LT(r.summary["saltation_margin"].get<double>(), 0.0);
  ASSERT_EQ(r.summary["warnings"].size(), 1u);
  EXPECT_NE(r.summary["warnings"][0].get<std::string>().find("saltation"), std::string::npos);
  // The paper's conditions are above it, without a warning.
  const auto p = run_case({"sweep=null"}, "salt_ok");
  EXPECT_GT(p.summary["saltation_margin"].get<double>(), 0.0);
  EXPECT_TRUE(p.summary["warnings"].empty());
}
