// SPDX-License-Identifier: BSD-3-Clause
// Numerical failure path end to end (the numerical guards): a NaN put into one cell after a
// given step (the advect scene's GRANFLOW_TEST_INJECT_NAN_STEP hook) must be caught by the
// per-step guard, reported with field, class, cell, position and time, leave a diagnostic dump of
// the failing state next to the run's outputs, and exit 3 without a summary.json.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "io/checkpoint.hpp"

namespace fs = std::filesystem;
using namespace granflow;

namespace {

struct Result {
  int code = -1;
  std::string output;
};

Result run(const std::string& cmd) {
  Result r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) r.output.append(buf, n);
  const int st = ::pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return r;
}

}  // namespace

TEST(DiagnosticDump, NanIsReportedDumpedAndExitsThree) {
  const fs::path out = fs::temp_directory_path() / ("granflow_nan_dump_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string cmd = "GRANFLOW_TEST_INJECT_NAN_STEP=7 '" + std::string(GRANFLOW_BINARY) + "' run '" +
                          std::string(GRANFLOW_CASES) + "/advect_box.yaml' --quiet --no-figures --out '" +
                          out.string() + "' --set 'mesh.cells=[40,40,1]'";
  const Result r = run(cmd);
  EXPECT_EQ(r.code, 3) << r.output;
  for (const char* s : {"non-finite", "f[class 0]", "in cell 800", " m, t = ", "diagnostic_step000007.h5"})
    EXPECT_NE(r.output.find(s), std::string::npos) << "message lacks '" << s << "':\n" << r.output;
  EXPECT_FALSE(fs::exists(out / "summary.json")) << "a failed run must not leave a summary";

  const fs::path dump = out / "diagnostic_step000007.h5";
  ASSERT_TRUE(fs::exists(dump));
  std::string scene, text;
  const Checkpoint c = read_checkpoint_file(dump.string(), &scene, &text);  // checksum verified
  EXPECT_EQ(scene, "advect");
  EXPECT_EQ(c.step, 7);
  EXPECT_GT(c.time, 0.0);
  EXPECT_NE(c.state.text("failure").find("in cell 800"), std::string::npos);
  // The dumped fractions are the failing state: the NaN where it was put, finite elsewhere.
  const auto& e = c.state.entries().at("fractions");
  ASSERT_EQ(e.dims.size(), 2u);
  const std::size_t nk = e.dims[1];
  int nans = 0;
  for (std::size_t i = 0; i < e.f64.size(); ++i)
    if (!std::isfinite(e.f64[i])) {
      ++nans;
      EXPECT_EQ(i, 800 * nk) << "NaN at the wrong place";
    }
  EXPECT_EQ(nans, 1);
  fs::remove_all(out);
}
