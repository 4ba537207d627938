// SPDX-License-Identifier: BSD-3-Clause
// The full process chain at a coarse resolution through the CLI: every stage closes its mass
// balance, the conveyor inlet is the mapped bin outlet, the bag's particle size is the conveyor
// outlet's Sauter mean, and the report references figures that exist.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
json read_json(const fs::path& p) {
  json j;
  std::ifstream(p) >> j;
  return j;
}

std::map<std::string, double> by_name(const json& s, const std::string& key) {
  std::map<std::string, double> m;
  const json& v = s.at(key);
  if (v.is_object()) {
    for (auto it = v.begin(); it != v.end(); ++it) m[it.key()] = it.value().get<double>();
  } else {
    for (std::size_t i = 0; i < v.size(); ++i) m[s.at("class_names")[i].get<std::string>()] = v[i].get<double>();
  }
  return m;
}
}  // namespace

TEST(ProcessChain, CoarseChainHandsOffAndConserves) {
  const fs::path out = fs::temp_directory_path() / ("granflow_chain_" + std::to_string(::getpid()));
  fs::remove_all(out);
  // Coarse stages: the bin on a 16 x 40 wedge; the other stages at their (cheap) defaults.
  const std::string cmd = std::string(GRANFLOW_BINARY) + " run " + GRANFLOW_CASES + "/process_chain.yaml --quiet --out " +
                          out.string() + " --set stages.bin.set.mesh.nr=16 --set stages.bin.set.mesh.nz=40" +
                          " > " + (out.string() + ".log") + " 2>&1";
  const int st = std::system(cmd.c_str());
  std::ifstream lf(out.string() + ".log");
  std::stringstream log;
  log << lf.rdbuf();
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << log.str();

  const json top = read_json(out / "summary.json");
  ASSERT_TRUE(top.contains("stages"));
  for (const char* stage : {"bin", "conveyor", "bag"}) {
    ASSERT_TRUE(top["stages"].contains(stage)) << stage;
    ASSERT_TRUE(fs::exists(out / stage / "summary.json")) << stage;
    EXPECT_LT(top["stages"][stage]["mass_balance_rel_error"].get<double>(), 1e-10) << stage;
  }

  // Conveyor inlet == mapped bin late-stage outlet (class_map coarse -> 5.2-3.9, fine -> 2.6-1.3).
  const auto bin = by_name(top["stages"]["bin"], "late_stage_outlet_mass_fraction_by_class");
  const YAML::Node conv_case = YAML::LoadFile((out / "conveyor" / "case.resolved.yaml").string());
  const YAML::Node inlet = conv_case["solids"]["inlet_mass_fractions"];
  const YAML::Node classes = conv_case["classes"];
  double bsum = 0;
  for (const auto& [k, v] : bin) bsum += v;
  for (std::size_t i = 0; i < classes.size(); ++i) {
    const std::string n = classes[i]["name"].as<std::string>();
    const double expect = n == "5.2-3.9 mm" ? bin.at("coarse") / bsum : (n == "2.6-1.3 mm" ? bin.at("fine") / bsum : 0.0);
    EXPECT_NEAR(inlet[i].as<double>(), expect, 1e-12) << n;
  }

  // Bag particle diameter == Sauter mean of the conveyor outlet distribution.
  const auto conv_out = by_name(top["stages"]["conveyor"], "outlet_mass_fraction_by_class");
  double w = 0, inv = 0;
  for (std::size_t i = 0; i < classes.size(); ++i) {
    const double f = conv_out.at(classes[i]["name"].as<std::string>());
    if (f <= 0) continue;
    w += f;
    inv += f / classes[i]["diameter_m"].as<double>();
  }
  const double sauter = w / inv;
  EXPECT_NEAR(top["stages"]["bag"]["particle_diameter_m"].get<double>() / sauter, 1.0, 1e-12);

  // The report shows figures that exist.
  ASSERT_TRUE(fs::exists(out / "report.html"));
  std::ifstream rf(out / "report.html");
  std::stringstream rs;
  rs << rf.rdbuf();
  const std::string html = rs.str();
  const std::regex img("<img src='([^']+)'");
  int n = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator(); ++it, ++n)
    EXPECT_TRUE(fs::exists(out / (*it)[1].str())) << (*it)[1];
  EXPECT_GE(n, 4) << "bin, conveyor (2) and bag figures";
  fs::remove_all(out);
  fs::remove(out.string() + ".log");
}
