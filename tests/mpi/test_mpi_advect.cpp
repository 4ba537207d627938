// SPDX-License-Identifier: BSD-3-Clause
// The advect scene domain-decomposed: the same case on 1 rank (no launcher) and under
// mpiexec -n 1, 2, 3, 4 must give bitwise identical cell fields in every output file (and the
// same mesh file and XDMF index), for first-order upwind and for MUSCL (van Leer, least-squares
// gradients, SSP-RK2), plus a MUSCL/superbee variant near the packing limit where the
// bound-preserving limiter acts. Monitors (class volumes, boundary outflows, L1 error) agree to
// 1e-13 relative: they are sums over cells whose order depends on the rank count.
// Scenes that are not decomposed refuse to run on more than one rank (input error, exit 2,
// naming the scene); tests/mpi/test_mpi_bin.cpp covers bin_discharge.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "mpi_launch.hpp"
#include "mpi_outputs.hpp"

namespace fs = std::filesystem;

namespace {

using namespace mpitest;

struct Variant {
  std::string name;
  std::string sets;
};

// A 40x40 version of cases/advect_box.yaml over 0.12 s (40 steps, 4 outputs).
const std::string kBase = " --set mesh.cells=[40,40,1] --set time.end_s=0.12 --set time.output_interval_s=0.04";

mpitest::Result run_advect(int ranks, const fs::path& out, const std::string& sets) {
  return mpitest::launch(ranks, std::string(GRANFLOW_BINARY) + " run " + GRANFLOW_CASES +
                                    "/advect_box.yaml --quiet --no-figures --out " + out.string() + kBase + sets);
}

void expect_identical_runs(const Variant& v) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const fs::path ref = scratch(v.name + "_serial");
  const auto r0 = run_advect(0, ref, v.sets);
  ASSERT_EQ(r0.rc, 0) << r0.output;
  const auto ref_sum = summary(ref);
  const auto ref_mon = monitor_rows(ref);
  ASSERT_GE(ref_sum["steps"].get<long>(), 20);
  std::vector<fs::path> ref_files;
  for (const auto& e : fs::directory_iterator(ref))
    if (e.path().extension() == ".h5") ref_files.push_back(e.path().filename());
  ASSERT_GE(ref_files.size(), 4u);  // mesh.h5 + 3 outputs

  for (int ranks : {1, 2, 3, 4}) {
    SCOPED_TRACE(v.name + " on " + std::to_string(ranks) + " ranks");
    const fs::path out = scratch(v.name + "_np" + std::to_string(ranks));
    const auto r = run_advect(ranks, out, v.sets);
    ASSERT_EQ(r.rc, 0) << r.output;
    const auto s = summary(out);
    EXPECT_EQ(s["ranks"].get<int>(), ranks);
    EXPECT_EQ(s["steps"], ref_sum["steps"]);
    EXPECT_EQ(s["cells"], ref_sum["cells"]);
    EXPECT_EQ(s["limited_stages"], ref_sum["limited_stages"]);
    // Extremes over all steps are of cell values: bitwise equal.
    EXPECT_EQ(s["min_fraction_seen"].get<double>(), ref_sum["min_fraction_seen"].get<double>());
    EXPECT_EQ(s["max_packing_seen"].get<double>(), ref_sum["max_packing_seen"].get<double>());
    EXPECT_EQ(slurp(out / "fields.xdmf"), slurp(ref / "fields.xdmf"));

    // Cell fields (and the mesh) bitwise.
    int compared = 0;
    for (const auto& f : ref_files) {
      const auto a = datasets(ref / f), b = datasets(out / f);
      ASSERT_FALSE(a.empty()) << f;
      ASSERT_EQ(a.size(), b.size()) << f;
      for (const auto& [name, bytes] : a) {
        ASSERT_TRUE(b.count(name)) << f << ":" << name;
        EXPECT_TRUE(bytes == b.at(name)) << f << ":" << name << " differs from the 1-rank run";
        ++compared;
      }
    }
    EXPECT_GE(compared, 3 * 4 + 4);

    // Monitors: sums over cells, 1e-13 relative (the CSV has 12 digits; summary.json all 17).
    for (const char* key : {"final_class_volumes_m3", "final_boundary_outflow_m3"})
      for (std::size_t k = 0; k < ref_sum[key].size(); ++k)
        EXPECT_TRUE(close_rel(s[key][k].get<double>(), ref_sum[key][k].get<double>(), 1e-13))
            << key << "[" << k << "]: " << s[key][k] << " vs " << ref_sum[key][k];
    EXPECT_TRUE(close_rel(s["l1_error_vs_exact"].get<double>(), ref_sum["l1_error_vs_exact"].get<double>(), 1e-13));
    EXPECT_LE(std::fabs(s["mass_balance_rel_error"].get<double>() - ref_sum["mass_balance_rel_error"].get<double>()),
              1e-13);
    const auto mon = monitor_rows(out);
    ASSERT_EQ(mon.size(), ref_mon.size());
    for (std::size_t i = 0; i < mon.size(); ++i) {
      ASSERT_EQ(mon[i].size(), ref_mon[i].size());
      for (std::size_t j = 0; j + 1 < mon[i].size(); ++j)  // last column: balance error, round-off itself
        EXPECT_TRUE(close_rel(mon[i][j], ref_mon[i][j], 1e-11)) << "monitors row " << i << " column " << j;
      EXPECT_LE(std::fabs(mon[i].back() - ref_mon[i].back()), 1e-13);
    }
  }
}

}  // namespace

TEST(MpiAdvect, UpwindBitwiseIdenticalOn1To4Ranks) {
  expect_identical_runs({"upwind", " --set transport.scheme=upwind"});
}

TEST(MpiAdvect, MusclBitwiseIdenticalOn1To4Ranks) {
  expect_identical_runs({"muscl", " --set transport.scheme=muscl --set transport.limiter=van_leer"});
}

// Superbee, CFL 1 and a packing limit just above the blob's packing: the bound-preserving
// limiter acts (limited_stages > 0), so its factors cross rank boundaries through the halo.
TEST(MpiAdvect, MusclWithActiveLimiterBitwiseIdenticalOn1To4Ranks) {
  const Variant v{"limited", " --set transport.limiter=superbee --set transport.cfl=1.0 --set transport.phi_max=0.6"};
  expect_identical_runs(v);
  const fs::path out = scratch("limited_check");
  ASSERT_EQ(run_advect(0, out, v.sets).rc, 0);
  EXPECT_GT(summary(out)["limited_stages"].get<long>(), 0) << "the limiter never acted: the variant tests nothing more";
}

TEST(MpiScenes, OtherScenesRefuseMoreThanOneRank) {
  const fs::path out = scratch("refuse");
  const auto r = mpitest::launch(2, std::string(GRANFLOW_BINARY) + " run " + GRANFLOW_CASES +
                                        "/paper_bag.yaml --quiet --no-figures --out " + out.string());
  EXPECT_EQ(r.rc, 2) << r.output;
  EXPECT_NE(r.output.find("scene 'bag_storage' runs on one MPI rank only"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "summary.json"));
}

// Restart on another rank count: a 3-rank run writes checkpoints every 10 steps; the 3-rank
// checkpoint's cell field is bitwise the 1-rank one (the same file content but the round-off of the
// monitor sums); continuing it from step 20 on 2 ranks, 1 rank (no launcher) and 4 ranks, with the
// later checkpoint and the later field files deleted, rewrites every field file bitwise equal to the
// uninterrupted 1-rank run's, and the same XDMF index.
TEST(MpiRestart, ThreeRankCheckpointContinuesBitwiseOnTwoOneAndFourRanks) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::string sets = " --set checkpoint.interval_steps=10 --set checkpoint.keep=100";
  const fs::path ref = scratch("restart_ref"), np3 = scratch("restart_np3");
  ASSERT_EQ(run_advect(0, ref, sets).rc, 0);
  const auto r3 = run_advect(3, np3, sets);
  ASSERT_EQ(r3.rc, 0) << r3.output;
  const long steps = summary(ref)["steps"].get<long>();
  ASSERT_GE(steps, 31) << "the case must run past the step-30 checkpoint";
  const auto c1 = datasets(ref / "checkpoints" / "checkpoint_000020.h5");
  const auto c3 = datasets(np3 / "checkpoints" / "checkpoint_000020.h5");
  ASSERT_TRUE(c1.count("state/fractions") && c3.count("state/fractions"));
  EXPECT_TRUE(c1.at("state/fractions") == c3.at("state/fractions")) << "3-rank checkpoint fractions differ";
  EXPECT_EQ(c1.at("state/fractions").size(), 40u * 40u * 2u * sizeof(double));  // global cells x classes

  std::vector<fs::path> ref_fields;
  for (const auto& e : fs::directory_iterator(ref))
    if (e.path().filename().string().rfind("fields_", 0) == 0) ref_fields.push_back(e.path().filename());
  ASSERT_EQ(ref_fields.size(), 4u);
  for (int ranks : {2, 0, 4}) {
    SCOPED_TRACE("restart on " + std::to_string(ranks) + " ranks (0: no launcher)");
    const fs::path out = scratch("restart_on_" + std::to_string(ranks));
    fs::copy(np3, out, fs::copy_options::recursive);
    for (const auto& e : fs::directory_iterator(out / "checkpoints"))
      if (e.path().filename() != "checkpoint_000010.h5" && e.path().filename() != "checkpoint_000020.h5")
        fs::remove(e.path());
    // Outputs after t(step 20) = 0.063 s: written again by the continued run.
    fs::remove(out / "fields_000002.h5");
    fs::remove(out / "fields_000003.h5");
    fs::remove(out / "summary.json");
    const auto r = mpitest::launch(ranks, std::string(GRANFLOW_BINARY) + " run " + GRANFLOW_CASES +
                                              "/advect_box.yaml --quiet --no-figures --restart --out " +
                                              out.string() + kBase + sets);
    ASSERT_EQ(r.rc, 0) << r.output;
    EXPECT_NE(r.output.find("restart from"), std::string::npos) << r.output;
    EXPECT_EQ(summary(out)["steps"].get<long>(), steps);
    EXPECT_EQ(slurp(out / "fields.xdmf"), slurp(ref / "fields.xdmf"));
    for (const auto& f : ref_fields) {
      const auto a = datasets(ref / f), b = datasets(out / f);
      ASSERT_FALSE(b.empty()) << f << " was not rewritten";
      for (const auto& [name, bytes] : a) {
        ASSERT_TRUE(b.count(name)) << f << ":" << name;
        EXPECT_TRUE(bytes == b.at(name)) << f << ":" << name << " differs from the uninterrupted 1-rank run";
      }
    }
    EXPECT_EQ(monitor_rows(out).size(), monitor_rows(ref).size());
  }
}

// Restart refusals and fallbacks on several ranks are rank 0's decisions, raised on every rank:
// a checkpoint of another case exits 2 with one message (no rank left waiting), and a corrupt
// newest checkpoint is renamed *.corrupt and the run continues from the previous one.
TEST(MpiRestart, AnotherCaseIsRefusedAndACorruptCheckpointFallsBackOnTwoRanks) {
  const std::string sets = " --set checkpoint.interval_steps=10";
  const fs::path out = scratch("restart_refuse");
  ASSERT_EQ(run_advect(0, out, sets).rc, 0);
  auto restart = [&](const std::string& more) {
    return mpitest::launch(2, std::string(GRANFLOW_BINARY) + " run " + GRANFLOW_CASES +
                                  "/advect_box.yaml --quiet --no-figures --restart --out " + out.string() + kBase +
                                  sets + more);
  };
  const auto other = restart(" --set transport.cfl=0.5");
  EXPECT_EQ(other.rc, 2) << other.output;
  const std::string msg = "checkpoint of a different case (transport.cfl";
  const auto first = other.output.find(msg);
  ASSERT_NE(first, std::string::npos) << other.output;
  EXPECT_EQ(other.output.find(msg, first + 1), std::string::npos) << "printed once:\n" << other.output;

  const auto newest = out / "checkpoints" / "checkpoint_000030.h5";
  ASSERT_TRUE(fs::exists(newest));
  std::ofstream(newest, std::ios::trunc) << "not a checkpoint";
  const auto r = restart("");
  EXPECT_EQ(r.rc, 0) << r.output;
  EXPECT_NE(r.output.find("restart from " + (out / "checkpoints" / "checkpoint_000020.h5").string()), std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(out / "checkpoints" / "checkpoint_000030.h5.corrupt"));
}

// A numerical failure on several ranks writes one diagnostic dump of the global state (every rank's
// cells in global order): the test hook puts a NaN into class 0 of global cell n/2 after step 5,
// on whichever rank owns it, and the dump holds it there and nowhere else.
TEST(MpiRestart, NumericalFailureWritesOneGlobalDiagnosticDump) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const fs::path out = scratch("nan_np3");
  const auto r = mpitest::launch(3, std::string(GRANFLOW_BINARY) + " run " + GRANFLOW_CASES +
                                        "/advect_box.yaml --quiet --no-figures --out " + out.string() + kBase,
                                 "GRANFLOW_TEST_INJECT_NAN_STEP=5");
  EXPECT_EQ(r.rc, 3) << r.output;
  const auto d = datasets(out / "diagnostic_step000005.h5");
  ASSERT_TRUE(d.count("state/fractions")) << r.output;
  const auto& bytes = d.at("state/fractions");
  ASSERT_EQ(bytes.size(), 40u * 40u * 2u * sizeof(double));
  std::vector<double> f(bytes.size() / sizeof(double));
  std::memcpy(f.data(), bytes.data(), bytes.size());
  int nans = 0;
  for (double x : f) nans += std::isnan(x) ? 1 : 0;
  EXPECT_EQ(nans, 1) << "one NaN, in its place of the global field";
  EXPECT_TRUE(std::isnan(f[(40u * 40u / 2u) * 2u])) << "the NaN is not at class 0 of global cell n/2";
  EXPECT_FALSE(fs::exists(out / "summary.json"));
}

// The guard across ranks: a NaN put into the middle cell (global id n/2) after step 3 by the test
// hook stops every rank with exit 3 and the 1-rank message (global cell id and its centroid),
// printed once. (An overfull blob at t = 0 no longer reaches the guard: it is an input error.)
TEST(MpiScenes, GuardStopsEveryRankWithTheOneRankMessage) {
  // From "numerical failure:" to the end of its line: mpiexec forwards a rank's stdout and stderr
  // separately, so a log line may land between "granflow: " and the rest of the message.
  auto failure_line = [](const std::string& out) {
    const auto b = out.find("numerical failure:");
    return b == std::string::npos ? std::string() : out.substr(b, out.find('\n', b) - b);
  };
  const std::string sets = " --set mesh.cells=[40,40,1]";
  const std::string env = "GRANFLOW_TEST_INJECT_NAN_STEP=3";
  const auto r1 = mpitest::launch(0, std::string(GRANFLOW_BINARY) + " run " + GRANFLOW_CASES +
                                         "/advect_box.yaml --quiet --no-figures --out " +
                                         scratch("guard_serial").string() + sets, env);
  ASSERT_EQ(r1.rc, 3) << r1.output;
  const std::string expected = failure_line(r1.output);
  ASSERT_NE(expected.find("cell"), std::string::npos) << r1.output;
  const auto r3 = mpitest::launch(3, std::string(GRANFLOW_BINARY) + " run " + GRANFLOW_CASES +
                                         "/advect_box.yaml --quiet --no-figures --out " +
                                         scratch("guard_np3").string() + sets, env);
  EXPECT_EQ(r3.rc, 3) << r3.output;
  EXPECT_EQ(failure_line(r3.output), expected) << r3.output;
  int n = 0;
  for (auto p = r3.output.find("numerical failure"); p != std::string::npos; p = r3.output.find("numerical failure", p + 1))
    ++n;
  EXPECT_EQ(n, 1) << "printed by rank 0 only:\n" << r3.output;
}
