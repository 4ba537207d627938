// SPDX-License-Identifier: BSD-3-Clause
// The good case runs and an existing run folder is guarded; --set overrides apply and unknown ones
// are refused. The table of malformed cases that used to live here (29 rows) is now part of
// tests/data/hostile_inputs.yaml, run by test_hostile_inputs.cpp.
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
