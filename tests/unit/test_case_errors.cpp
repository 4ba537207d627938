// Malformed case files: each must exit non-zero with a message that names the offending key (or
// the file and line for syntax errors) and must not create the output folder.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>
#include <sys/wait.h>

#include "core/error.hpp"
#include "io/case.hpp"

namespace fs = std::filesystem;

namespace {

const char* kGood = R"(scene: advect
classes:
  - {name: fine, diameter_m: 2.6e-3}
  - {name: coarse, diameter_m: 5.2e-3}
mesh: {type: box, cells: [8, 8, 1], lower: [0, 0, 0], upper: [1, 1, 0.125]}
velocity: {type: uniform, value_m_s: [1.0, 0.0, 0.0]}
initial:
  background: [0.1, 0.2]
  blobs:
    - {center: [0.5, 0.5, 0.0], radius_m: 0.2, fractions: [0.3, 0.3]}
boundaries:
  xmin: {type: inflow, fractions: [0.2, 0.2]}
  xmax: {type: outflow}
time: {end_s: 0.05, output_interval_s: 0.05}
)";

struct BadCase {
  const char* what;
  std::string text;      // full case text
  const char* expect;    // substring the error message must contain
};

std::string replace(std::string s, const std::string& a, const std::string& b) {
  const auto i = s.find(a);
  if (i == std::string::npos) throw std::runtime_error("fixture edit not found: " + a);
  return s.replace(i, a.size(), b);
}

struct RunResult {
  int rc;
  std::string out;
};

RunResult run_granflow(const std::string& args) {
  const std::string cmd = std::string(GRANFLOW_BINARY) + " " + args + " 2>&1";
  RunResult r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) r.out += buf;
  const int st = pclose(p);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
  return r;
}

fs::path scratch() {
  const fs::path d = fs::temp_directory_path() / ("granflow_bad_cases_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(CaseErrors, GoodCaseRuns) {
  const fs::path d = scratch();
  std::ofstream(d / "good.yaml") << kGood;
  const RunResult r = run_granflow("run " + (d / "good.yaml").string() + " --quiet --out " + (d / "good_out").string());
  EXPECT_EQ(r.rc, 0) << r.out;
  EXPECT_TRUE(fs::exists(d / "good_out" / "summary.json"));
  // A second run into the same folder is refused without --overwrite, and the folder is kept.
  const RunResult again = run_granflow("run " + (d / "good.yaml").string() + " --quiet --out " + (d / "good_out").string());
  EXPECT_NE(again.rc, 0);
  EXPECT_NE(again.out.find("--overwrite"), std::string::npos) << again.out;
  EXPECT_TRUE(fs::exists(d / "good_out" / "summary.json"));
  fs::remove_all(d);
}

TEST(CaseErrors, EveryMalformedCaseIsRefusedWithItsKeyAndNoOutput) {
  const std::string g = kGood;
  const std::vector<BadCase> cases = {
      {"YAML syntax error", replace(g, "cells: [8, 8, 1]", "cells: [8, 8, 1"), "line"},
      {"unknown top-level key", g + "tiem: {end_s: 1}\n", "did you mean 'time'"},
      {"unknown nested key", replace(g, "end_s: 0.05", "end_s: 0.05, ouput_interval_s: 1"), "time.ouput_interval_s"},
      {"wrong type (text for number)", replace(g, "end_s: 0.05", "end_s: soon"), "time.end_s"},
      {"wrong type (list for mapping)", replace(g, "time: {end_s: 0.05, output_interval_s: 0.05}", "time: [1, 2]"), "time"},
      {"negative diameter", replace(g, "diameter_m: 2.6e-3", "diameter_m: -2.6e-3"), "classes.0.diameter_m"},
      {"zero diameter", replace(g, "diameter_m: 5.2e-3", "diameter_m: 0"), "classes.1.diameter_m"},
      {"fractions summing over 1", replace(g, "fractions: [0.3, 0.3]", "fractions: [0.7, 0.6]"), "fractions"},
      {"inflow above packing limit", replace(g, "fractions: [0.2, 0.2]", "fractions: [0.4, 0.4]"), "boundaries.xmin.fractions"},
      {"wrong number of fractions", replace(g, "background: [0.1, 0.2]", "background: [0.1]"), "initial.background"},
      {"zero cells", replace(g, "cells: [8, 8, 1]", "cells: [0, 8, 1]"), "mesh.cells"},
      {"non-integer cells", replace(g, "cells: [8, 8, 1]", "cells: [8.5, 8, 1]"), "mesh.cells"},
      {"inverted box", replace(g, "upper: [1, 1, 0.125]", "upper: [-1, 1, 0.125]"), "mesh.upper"},
      {"missing mesh file", replace(g, "mesh: {type: box, cells: [8, 8, 1], lower: [0, 0, 0], upper: [1, 1, 0.125]}",
                                    "mesh: {type: gmsh, file: no_such_mesh.msh}"), "mesh.file"},
      {"NaN literal", replace(g, "end_s: 0.05", "end_s: .nan"), "time.end_s"},
      {"Inf literal", replace(g, "radius_m: 0.2", "radius_m: .inf"), "radius_m"},
      {"unknown scene", replace(g, "scene: advect", "scene: advection"), "did you mean 'advect'"},
      {"unknown patch", replace(g, "xmax: {type: outflow}", "xmaxx: {type: outflow}"), "did you mean 'xmax'"},
      {"unknown boundary type", replace(g, "xmax: {type: outflow}", "xmax: {type: outlet}"), "boundaries.xmax.type"},
      {"duplicate class name", replace(g, "name: coarse", "name: fine"), "used twice"},
      {"cfl above 1", g + "transport: {cfl: 1.5}\n", "transport.cfl"},
      {"phi_max of 1", g + "transport: {phi_max: 1.0}\n", "transport.phi_max"},
      {"unknown limiter", g + "transport: {limiter: vanleer}\n", "did you mean 'van_leer'"},
      {"negative end time", replace(g, "end_s: 0.05", "end_s: -1"), "time.end_s"},
      {"huge mesh refused before allocating", replace(g, "cells: [8, 8, 1]", "cells: [100000, 100000, 1000]"), "GB"},
      {"mesh larger than memory", replace(g, "cells: [8, 8, 1]", "cells: [1000, 1000, 1000]"), "GB, but this machine has"},
      {"not a mapping", "- just\n- a list\n", "mapping"},
      {"empty file", "", "mapping"},
      {"missing required section", replace(g, "velocity: {type: uniform, value_m_s: [1.0, 0.0, 0.0]}\n", ""), "velocity"},
  };
  ASSERT_GE(cases.size(), 15u);
  const fs::path d = scratch();
  int i = 0;
  for (const auto& c : cases) {
    const fs::path file = d / ("bad_" + std::to_string(i) + ".yaml");
    const fs::path out = d / ("out_" + std::to_string(i));
    std::ofstream(file) << c.text;
    const RunResult r = run_granflow("run " + file.string() + " --quiet --out " + out.string());
    EXPECT_NE(r.rc, 0) << c.what << ": accepted\n" << r.out;
    EXPECT_EQ(r.rc, 2) << c.what << ": input errors exit with 2\n" << r.out;
    EXPECT_NE(r.out.find(c.expect), std::string::npos) << c.what << ": message lacks '" << c.expect << "':\n" << r.out;
    EXPECT_NE(r.out.find(file.string()), std::string::npos) << c.what << ": message lacks the file name:\n" << r.out;
    EXPECT_FALSE(fs::exists(out)) << c.what << ": output folder was created";
    ++i;
  }
  fs::remove_all(d);
}

TEST(CaseErrors, OverridesApplyAndUnknownOverrideIsRejected) {
  auto cf = granflow::CaseFile::from_string(kGood, "mem.yaml", {"time.end_s=0.5", "mesh.cells.0=4"});
  auto root = cf->root();
  EXPECT_DOUBLE_EQ(root.child("time").number("end_s", granflow::Range::positive()), 0.5);
  EXPECT_THROW(granflow::CaseFile::from_string(kGood, "mem.yaml", {"time.end_s"}), granflow::InputError);
  const fs::path d = scratch();
  std::ofstream(d / "good.yaml") << kGood;
  const RunResult r = run_granflow("check " + (d / "good.yaml").string() + " --set time.ned_s=1");
  EXPECT_EQ(r.rc, 2) << r.out;
  EXPECT_NE(r.out.find("time.ned_s"), std::string::npos) << r.out;
  fs::remove_all(d);
}
