// SPDX-License-Identifier: BSD-3-Clause
// The paper's bag case (Christakis et al. §3.3, Figure 5) through the scene: summary keys, centre temperature,
// moisture migration away from and back towards the wall with the cycle, where the cake is
// hardest, 5 days > 1 day, and gold values of this implementation with justified tolerances.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "io/case.hpp"
#include "io/output.hpp"
#include "scenes/scene.hpp"

using namespace granflow;

namespace {

const std::string paper_case = std::string(GRANFLOW_CASES) + "/paper_bag.yaml";

struct Row {
  double dist, temp_c, moist_pct, sigma;
  bool bulk;
};

struct PaperRun {
  Json summary;
  std::map<double, std::vector<Row>> profiles;
  std::string out;
};

PaperRun run_paper(const std::vector<std::string>& overrides, const std::string& tag) {
  auto cf = CaseFile::load(paper_case, overrides);
  auto scene = make_scene(cf->root());
  cf->check_unknown_keys();
  PaperRun r;
  r.out = ::testing::TempDir() + "granflow_paper_bag_" + tag + "_" + std::to_string(::getpid());
  prepare_output_dir(r.out, true);
  r.summary = scene->run(RunContext{r.out, cf->resolved_yaml(), false});
  std::ifstream in(join_path(r.out, "profiles.csv"));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> c;
    for (std::string f; std::getline(ss, f, ',');) c.push_back(f);
    r.profiles[std::stod(c[0])].push_back({std::stod(c[5]), std::stod(c[7]), std::stod(c[8]), std::stod(c[14]),
                                           c[6] == "bulk"});
  }
  return r;
}

// Water held by the solids (per unit strip area, in % x m) between the wall and `depth`.
double near_wall_moisture(const std::vector<Row>& p, double depth) {
  double prev = 0, s = 0;
  for (const Row& w : p) {
    const double edge = 2 * w.dist - prev;  // cells are listed in distance order on the strip
    if (w.bulk && w.dist < depth) s += w.moist_pct * (edge - prev);
    prev = edge;
  }
  return s;
}

const Row& first_bulk(const std::vector<Row>& p) {
  for (const Row& w : p)
    if (w.bulk) return w;
  return p.front();
}

}  // namespace

TEST(PaperBag, OneDayAndFiveDays) {
  const PaperRun day = run_paper({}, "1day");
  const Json& s = day.summary;
  for (const char* k : {"cells", "steps", "mass_balance_rel_error", "water_balance_rel_error", "energy_balance_rel_error",
                        "max_caking_strength_pa", "max_caking_strength_position_m"})
    EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_EQ(s["cells"].get<long>(), 125);
  EXPECT_EQ(s["steps"].get<long>(), 1440);
  EXPECT_LT(s["water_balance_rel_error"].get<double>(), 1e-10);
  EXPECT_LT(s["energy_balance_rel_error"].get<double>(), 1e-10);

  // Seed §3.3: no detectable change towards the centre; the criterion is < 0.5 K over 24 h.
  EXPECT_LT(s["centre_temperature_change_k"].get<double>(), 0.5);

  // Moisture migration with the cycle. Day (0-12 h, 40 C): the warmed layer desorbs and moisture
  // moves away from the wall; night (12-24 h, 10 C): it comes back and condenses at the wall.
  const auto& p0 = day.profiles.at(0.0);
  const auto& p12 = day.profiles.at(43200.0);
  const auto& p24 = day.profiles.at(86400.0);
  const double x0 = first_bulk(p0).moist_pct;
  EXPECT_NEAR(x0, 0.068, 1e-12);
  EXPECT_LT(first_bulk(p12).moist_pct, 0.5 * x0) << "day: the material next to the wall dries";
  EXPECT_GT(first_bulk(p24).moist_pct, 1.5 * x0) << "night: moisture returns and condenses at the wall";
  const double m0 = near_wall_moisture(p0, 0.05), m12 = near_wall_moisture(p12, 0.05),
               m24 = near_wall_moisture(p24, 0.05);
  EXPECT_LT(m12, 0.8 * m0) << "moisture moved away from the wall during the day";
  EXPECT_GT(m24, m12 * 1.2) << "and back towards it during the night";
  // Temperature changes only within the diurnal layer (diurnal penetration depth sqrt(2 a / omega) ~ 6-7 cm).
  for (const Row& w : p12) {
    if (w.dist > 0.3) {
      EXPECT_NEAR(w.temp_c, 18.0, 0.5) << "at " << w.dist << " m";
    }
  }

  // Hardest cake in the material next to the wall: within the diurnal layer (0.1 m) and the
  // first bulk cell within 10 % of the maximum (after one day the strength is a plateau over the
  // first ~5 cm: the layer that dried in the day and gave moisture back to the wall at night).
  const double smax = s["max_caking_strength_pa"].get<double>();
  EXPECT_GT(smax, 0.0);
  EXPECT_LT(s["max_caking_strength_position_m"].get<double>(), 0.1);
  EXPECT_GT(first_bulk(p24).sigma, 0.9 * smax);
  for (const Row& w : p24) {
    if (w.dist > 0.35) {
      EXPECT_LT(w.sigma, 0.01 * smax) << "no cake in the undisturbed core, at " << w.dist << " m";
    }
  }

  // Gold values of this implementation (sugar.yaml constants, default mesh, dt = 60 s). The
  // tolerance of 2 % is far above run-to-run round-off (~1e-12) and catches a changed constant,
  // bridge law or coupling (e.g. contact_fraction 0.2 -> 0.25 moves it by 12 %).
  EXPECT_NEAR(smax, 13310.0, 0.02 * 13310.0);

  const PaperRun five = run_paper({"time.end_s=432000", "outputs.times_s=[432000]", "outputs.fields_hdf5=false"}, "5day");
  const double s5 = five.summary["max_caking_strength_pa"].get<double>();
  EXPECT_GT(s5, 1.5 * smax) << "repeated cycles harden the cake (Christakis et al. §3.3)";
  // After several cycles the hard cake sits against the lining (the first bulk cell, 5-7 mm).
  EXPECT_LT(five.summary["max_caking_strength_position_m"].get<double>(), 0.01);
  EXPECT_LT(five.summary["water_balance_rel_error"].get<double>(), 1e-10);
  EXPECT_LT(five.summary["energy_balance_rel_error"].get<double>(), 1e-10);

  // Outputs of the paper case.
  for (const char* f : {"profiles.csv", "monitors.csv", "fields.xdmf", "mesh.h5", "material.resolved.yaml"})
    EXPECT_TRUE(std::ifstream(join_path(day.out, f)).good()) << f;
}
