// SPDX-License-Identifier: BSD-3-Clause
// The conical mass-flow hopper (cases/conical_hopper.yaml, its mesh made by gmsh from
// cases/meshes/conical_hopper.geo) through the bin_discharge scene, coarsened to 3,200 hexes (a few
// seconds on one core): no stagnant material, a discharge time equal to the filled volume over the
// outlet rate, mass balance, Jenike's flow-pattern check, and first-in-first-out discharge of a
// vertically stratified fill against the plug-flow prediction. Also: the large 3D bin case
// (cases/hopper3d_large.yaml) stays a valid case (checked at a small nz, the 2M cells are not built).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/constants.hpp"
#include "core/bin_mesh.hpp"
#include "io/case.hpp"
#include "io/output.hpp"
#include "scenes/scene.hpp"

using namespace granflow;

namespace {

// The .geo's defaults, as in the case file.
constexpr double kR = 0.275, kRo = 0.0375, kHcone = 0.7, kHcyl = 0.5, kH = kHcone + kHcyl, kQ = 2.8e-3;

// Fill: 90 % fines at the bottom, 10 % at the top, linear in z and the same at every radius (the
// axis and wall compositions are equal), so the outlet composition says where the leaving
// material was. Segregation is off: this is a test of the bulk flow alone.
const std::vector<std::string> kStratified = {
    "fill.mean=null",          "fill.axis=[0.9, 0.1]",     "fill.wall=[0.9, 0.1]",
    "fill.axis_top=[0.1, 0.9]", "fill.wall_top=[0.1, 0.9]", "segregation.percolation.enabled=false",
    "segregation.shear_induced.enabled=false", "segregation.diffusion.enabled=false"};
double stratified_fines(double z) { return 0.9 - 0.8 * z / kH; }

struct HopperRun {
  Json summary;
  std::vector<std::vector<double>> rows;  // monitors.csv
  std::vector<std::string> cols;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no monitor column " << name;
    return 0;
  }
};

HopperRun run_hopper() {
  std::vector<std::string> o = {"mesh.geo_parameters.n_core=4", "mesh.geo_parameters.n_ring=4",
                                "mesh.geo_parameters.n_cone=24", "mesh.geo_parameters.n_cyl=16",
                                "time.field_times_s=[]"};
  o.insert(o.end(), kStratified.begin(), kStratified.end());
  auto cf = CaseFile::load(std::string(GRANFLOW_CASES) + "/conical_hopper.yaml", o);
  auto scene = make_scene(cf->root());
  cf->check_unknown_keys();
  const std::string out = ::testing::TempDir() + "granflow_conical_hopper_" + std::to_string(::getpid());
  prepare_output_dir(out, true);
  HopperRun r;
  r.summary = scene->run(RunContext{out, cf->resolved_yaml(), false});
  std::ifstream in(out + "/monitors.csv");
  std::string line;
  std::getline(in, line);
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) r.cols.push_back(c);
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::vector<double> v;
    for (std::string c; std::getline(ls, c, ',');) v.push_back(std::stod(c));
    r.rows.push_back(v);
  }
  return r;
}

const HopperRun& hopper() {
  static const HopperRun r = run_hopper();
  return r;
}

// Packed volume of the full hopper below height z (circular sections; the mesh's polygonal
// sections are a constant share of them, which cancels in volume fractions).
double volume_below(double z) {
  if (z <= kHcone) {
    const double r = kRo + (kR - kRo) * z / kHcone;
    return kPi / 3.0 * z * (kRo * kRo + kRo * r + r * r);
  }
  return volume_below(kHcone) + kPi * kR * kR * (std::min(z, kH) - kHcone);
}

// Height below which a share x of the hopper's volume lies.
double height_of_share(double x) {
  double lo = 0, hi = kH;
  for (int i = 0; i < 80; ++i) {
    const double m = 0.5 * (lo + hi);
    (volume_below(m) < x * volume_below(kH) ? lo : hi) = m;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

TEST(ConicalHopper, MeshAndJenikeCheck) {
  const Json& s = hopper().summary;
  EXPECT_EQ(s["cells"].get<long>(), 3200);
  // The cone's facets lean a little less than the cone (tan a' = tan a cos(pi/N), N = 16 sectors):
  // between 18.3 and the design's atan(0.2375 / 0.7) = 18.74 deg.
  const double a = s["wall_half_angle_deg"].get<double>();
  EXPECT_GT(a, 18.3);
  EXPECT_LT(a, 18.75);
  // Arnold & McLean's approximation to Jenike's boundary for d = 40, phi_w = 20 deg (the case's
  // material): 90 - arccos(0.27786) / 2 - 20 = 90 - 36.934 - 20 = 33.07 deg, by hand.
  EXPECT_NEAR(s["mass_flow_limit_half_angle_deg"].get<double>(), 33.07, 0.01);
  EXPECT_EQ(s["expected_flow_pattern"].get<std::string>(), "mass_flow");
  // The flat-bottomed bin's cone geometry is not reported for a hopper.
  EXPECT_FALSE(s.contains("geometric_discharge_time_s"));
  EXPECT_FALSE(s.contains("channel_breakthrough_time_s"));
  // The filled volume is the hopper's: cone frustum + cylinder = 0.18282 m^3 (the mesh's polygonal
  // sections scale volume and outlet area alike, so the share cancels to ~1e-4).
  EXPECT_NEAR(s["filled_volume_m3"].get<double>(), volume_below(kH), 2e-4 * volume_below(kH));
}

TEST(ConicalHopper, NothingStaysBehind) {
  // Mass flow: every column above the outlet flows, so the hopper empties completely. What is
  // left is what the step budgets leave in a draining cell (each step takes at most a share of a
  // cell's content, so the last material drains geometrically until the run stops after 2 s of
  // no flow): measured 6e-10 of the fill. The funnel-flow paper bin keeps 0.119 (its stagnant
  // cone at the angle of repose), so 1e-6 separates the two by five orders of magnitude.
  const Json& s = hopper().summary;
  EXPECT_LT(s["stagnant_fraction"].get<double>(), 1e-6);
  EXPECT_GE(s["stagnant_fraction"].get<double>(), 0.0);
}

TEST(ConicalHopper, DischargeTimeIsFilledVolumeOverRate) {
  // In mass flow the outlet runs at the prescribed rate until the hopper is empty, so the time to
  // 99.5 % of the discharged mass is 0.995 V / Q (65.0 s). Only the last cells' geometric
  // drain-out makes it differ; 0.3 % allows for that (measured 1e-5 relative).
  const Json& s = hopper().summary;
  const double expect = 0.995 * s["filled_volume_m3"].get<double>() / kQ;
  EXPECT_NEAR(s["discharge_time_s"].get<double>(), expect, 3e-3 * expect);
  EXPECT_NEAR(s["filled_volume_discharge_time_s"].get<double>(), volume_below(kH) / kQ, 0.02);
  // The outlet rate stays at Q rho_b = 2.8 kg/s (times the mesh's polygonal share of the circle:
  // the monitors are per mesh) from 1 s until 95 % of that time (monitor rows are 0.5 s averages;
  // the first includes the start-up of the channel budgets). Round-off only: 1e-9.
  const HopperRun& r = hopper();
  const int it = r.col("time_s"), iq = r.col("outlet_mass_rate_kg_s");
  const double rate = kQ * 1000.0 * s["sector_fraction"].get<double>();
  int checked = 0;
  for (const auto& row : r.rows)
    if (row[it] >= 1.0 && row[it] <= 0.95 * expect) {
      EXPECT_NEAR(row[iq], rate, 1e-9 * rate) << "t = " << row[it];
      ++checked;
    }
  EXPECT_GT(checked, 100);
}

TEST(ConicalHopper, MassBalanceAndBounds) {
  const Json& s = hopper().summary;
  EXPECT_LE(s["mass_balance_rel_error"].get<double>(), 1e-12);
  EXPECT_GE(s["min_fraction_seen"].get<double>(), 0.0);
  EXPECT_LE(s["max_packing_seen"].get<double>(), s["phi_max"].get<double>());
  EXPECT_EQ(s["steps_with_limiter_sweeps"].get<long>(), 0);  // bounds kept by the flow budgets
}

TEST(ConicalHopper, FirstInFirstOut) {
  // Plug flow through rays converging on the outlet: horizontal layers stay horizontal and leave
  // in the order they were filled, so when a share X of the material has left, the outlet carries
  // the layer at the height z(X) below which that share lay: fines 0.9 - 0.8 z(X) / H. The
  // upwind scheme smears the linear fill profile by sqrt(dz L) (~0.15 m here), which only shows
  // within that distance of the bottom and the top, where the profile ends: compared for X in
  // [0.05, 0.8] within 0.03 (measured 0.010 at this resolution), and the outlet fines must fall
  // throughout (an older layer never comes out after a younger one; 2e-3 for the 0.5 s rows,
  // measured: never rises). The funnel-flow paper bin with the same fill fails every check here
  // (deviation up to 0.70, rises of 0.013, first 5 % at 0.29 fines, last 20 % at 0.73): its
  // channel brings top material down long before the bottom material beside it has left.
  const HopperRun& r = hopper();
  const int im = r.col("discharged_mass_kg"), ic = r.col("outlet_mass_fraction_fine");
  const double total = r.rows.back()[im];
  double prev = 1.0;
  int compared = 0;
  for (std::size_t i = 1; i < r.rows.size(); ++i) {
    const double m0 = r.rows[i - 1][im], m1 = r.rows[i][im];
    if (m1 - m0 < 1e-3 * total) continue;  // no outflow in this interval
    const double x = 0.5 * (m0 + m1) / total, c = r.rows[i][ic];
    EXPECT_LE(c, prev + 2e-3) << "X = " << x;
    prev = c;
    if (x >= 0.05 && x <= 0.8) {
      EXPECT_NEAR(c, stratified_fines(height_of_share(x)), 0.03) << "X = " << x;
      ++compared;
    }
  }
  EXPECT_GT(compared, 60);
  const Json& s = r.summary;
  // First 5 % of the mass (the bottom of the cone) and the last 20 % (the top of the cylinder).
  EXPECT_GT(s["early_stage_outlet_mass_fraction_by_class"]["fine"].get<double>(), 0.72);
  EXPECT_LT(s["late_stage_outlet_mass_fraction_by_class"]["fine"].get<double>(), 0.25);
}

TEST(LargeCases, Hopper3dLargeIsAValidCase) {
  // Building the 2,022,400 cells takes ~15 s, so the case's keys are checked at nz = 2 and its
  // size from one layer of the generator at the case's own resolution.
  const std::string path = std::string(GRANFLOW_CASES) + "/hopper3d_large.yaml";
  auto cf = CaseFile::load(path, {"mesh.nz=2"});
  auto scene = make_scene(cf->root());
  cf->check_unknown_keys();
  EXPECT_EQ(scene->name(), "bin_discharge");
  auto full = CaseFile::load(path);
  const CaseNode m = full->root().child("mesh");
  CylinderBinSpec c;
  c.n_core = static_cast<Index>(m.integer("n_core", 1, 100000));
  c.n_ring = static_cast<Index>(m.integer("n_ring", 1, 100000));
  c.nz = 1;
  const long layer = cylinder_bin_source(c).n_cells();
  EXPECT_GE(layer * m.integer("nz", 1, 1000000), 2000000L);
}
