// SPDX-License-Identifier: BSD-3-Clause
// The run folder as a boundary (a hostile output path), through the real binary: a run writes
// only inside its own folder and never through a symbolic link, keeps a manifest of what it wrote
// (.granflow_run.json), and --overwrite / --restart delete only what a manifest lists; a folder
// that is not a run is never used. Also the figure step with a hostile folder name (root cause 1)
// and the source-level promise that no shell is ever started.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/stat.h>

#include <regex>

#include "../table_runner.hpp"
#include "io/output.hpp"

using namespace granflow_tables;

namespace {

const char* const kAdvect = kSmallAdvectCase;

struct Scratch {
  fs::path d;
  fs::path case_file;
  explicit Scratch(const std::string& tag) : d(make_scratch("runfolder_" + tag)) {
    case_file = d / "advect.yaml";
    std::ofstream(case_file) << kAdvect;
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(d, ec);
  }
  RunResult run(const fs::path& out, std::vector<std::string> extra = {}) const {
    std::vector<std::string> a{"run", case_file.string(), "--out", out.string(), "--quiet", "--no-figures"};
    a.insert(a.end(), extra.begin(), extra.end());
    return run_granflow(a, 120);
  }
};

nlohmann::json manifest(const fs::path& out) { return nlohmann::json::parse(slurp(out / ".granflow_run.json")); }

}  // namespace

TEST(RunFolder, ARunRecordsEveryFileItWroteInItsManifest) {
  Scratch s("manifest");
  const fs::path out = s.d / "out";
  const RunResult r = s.run(out);
  ASSERT_EQ(r.rc, 0) << r.out;
  const auto m = manifest(out);
  std::set<std::string> listed;
  for (const auto& f : m["files"]) listed.insert(f.get<std::string>());
  // Every regular file in the folder but the manifest is listed, and every listed file exists.
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), out).string();
    if (rel == ".granflow_run.json") continue;
    EXPECT_TRUE(listed.count(rel)) << rel << " is not in the manifest";
  }
  for (const auto& f : listed) {
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
    // Every name a run writes is one --overwrite may delete (src/io/output.hpp, is_output_name).
    EXPECT_TRUE(granflow::is_output_name(f)) << f << " is not in the list of names granflow writes";
  }
  EXPECT_TRUE(listed.count("summary.json"));
  EXPECT_TRUE(listed.count("fields.xdmf"));
}

// "--out a/missing/../b" names a/b: the run is written there by that one name, and no folder
// "missing" is made (a component the checks never saw is never used).
TEST(RunFolder, AFolderNamedThroughDotDotIsUsedByItsNormalName) {
  Scratch s("dotdot");
  const RunResult r = s.run(s.d / "missing" / ".." / "out");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_TRUE(fs::exists(s.d / "out" / "summary.json"));
  EXPECT_FALSE(fs::exists(s.d / "missing"));
}

TEST(RunFolder, OverwriteDeletesOnlyWhatTheRunWrote) {
  Scratch s("overwrite");
  const fs::path out = s.d / "out";
  ASSERT_EQ(s.run(out).rc, 0);
  std::ofstream(out / "notes.txt") << "my notes\n";
  fs::create_directories(out / "mine");
  std::ofstream(out / "mine" / "data.csv") << "1,2\n";
  // Without --overwrite: refused, nothing changed.
  const auto before = snapshot(out);
  const RunResult again = s.run(out);
  EXPECT_EQ(again.rc, 4) << again.out;
  EXPECT_NE(again.out.find("holds a previous run"), std::string::npos) << again.out;
  EXPECT_EQ(snapshot(out), before);
  // With --overwrite: the run's files are replaced, the user's kept.
  const RunResult over = s.run(out, {"--overwrite"});
  ASSERT_EQ(over.rc, 0) << over.out;
  EXPECT_EQ(slurp(out / "notes.txt"), "my notes\n");
  EXPECT_EQ(slurp(out / "mine" / "data.csv"), "1,2\n");
  EXPECT_TRUE(fs::exists(out / "summary.json"));
}

TEST(RunFolder, AFolderThatIsNotARunIsNeverUsed) {
  Scratch s("notarun");
  const fs::path out = s.d / "out";
  fs::create_directories(out);
  std::ofstream(out / "mesh.h5") << "the user's own mesh\n";
  std::ofstream(out / "summary.json") << "{\"mine\": true}\n";
  const auto before = snapshot(out);
  for (const std::vector<std::string>& extra : {std::vector<std::string>{}, {"--overwrite"}, {"--restart"}}) {
    const RunResult r = s.run(out, extra);
    SCOPED_TRACE(extra.empty() ? "plain" : extra[0]);
    EXPECT_EQ(r.rc, 4) << r.out;
    EXPECT_NE(r.out.find("no granflow run wrote"), std::string::npos) << r.out;
    EXPECT_EQ(snapshot(out), before) << "a folder that is not a run was changed";
  }
  // An empty folder is used as it is.
  const fs::path empty = s.d / "empty";
  fs::create_directories(empty);
  EXPECT_EQ(s.run(empty).rc, 0);
}

TEST(RunFolder, LinksInsideTheFolderAreRefusedAndTheirTargetsUntouched) {
  Scratch s("links");
  const fs::path outside = s.d / "outside";
  fs::create_directories(outside);
  std::ofstream(outside / "precious.txt") << "keep me\n";
  const auto outside_before = snapshot(outside);
  // A previous run, then a link planted where the run writes: a file, a folder, a sub-folder.
  struct Plant {
    std::string name;
    fs::path target;
  };
  const std::vector<Plant> plants{{"monitors.csv", outside / "precious.txt"},
                                  {"checkpoints", outside},
                                  {"fields_000001.h5", outside / "precious.txt"},
                                  {".granflow_write_probe", outside / "precious.txt"}};
  for (const auto& p : plants) {
    SCOPED_TRACE(p.name);
    const fs::path out = s.d / ("out_" + p.name);
    ASSERT_EQ(s.run(out).rc, 0);
    std::error_code ec;
    fs::remove_all(out / p.name, ec);
    fs::create_symlink(p.target, out / p.name);
    for (const std::vector<std::string>& extra : {std::vector<std::string>{"--overwrite"}, {"--restart"}}) {
      const RunResult r = s.run(out, extra);
      EXPECT_EQ(r.rc, 4) << r.out;
      EXPECT_NE(r.out.find("symbolic link"), std::string::npos) << r.out;
      EXPECT_TRUE(fs::is_symlink(out / p.name));
    }
    EXPECT_EQ(snapshot(outside), outside_before) << "a link's target was changed";
  }
  // --out itself a link: refused, nothing written through it.
  fs::create_symlink(outside, s.d / "out_link");
  const RunResult r = s.run(s.d / "out_link");
  EXPECT_EQ(r.rc, 4) << r.out;
  EXPECT_EQ(snapshot(outside), outside_before);
}

// A FIFO in a previous run's folder (where a restart would read a piece mesh back) is refused
// before anything opens it, so no run blocks on it.
TEST(RunFolder, AFifoInsideTheFolderIsRefusedWithoutBlocking) {
  Scratch s("fifo");
  const fs::path out = s.d / "out";
  ASSERT_EQ(s.run(out).rc, 0);
  fs::remove(out / "mesh.h5");
  ASSERT_EQ(::mkfifo((out / "mesh.h5").c_str(), 0644), 0);
  for (const std::vector<std::string>& extra : {std::vector<std::string>{"--overwrite"}, {"--restart"}}) {
    const RunResult r = run_granflow({"run", s.case_file.string(), "--out", out.string(), "--quiet", "--no-figures",
                                      extra[0]},
                                     60);
    EXPECT_FALSE(r.timed_out);
    EXPECT_EQ(r.rc, 4) << r.out;
    EXPECT_NE(r.out.find("a FIFO, socket or device"), std::string::npos) << r.out;
  }
}

// A manifest that lists a user's own files (forged, or edited) cannot make --overwrite delete
// them: only names granflow writes are ever deleted.
TEST(RunFolder, AForgedManifestCannotDeleteFilesGranflowNeverWrites) {
  Scratch s("forged");
  const fs::path out = s.d / "out";
  ASSERT_EQ(s.run(out).rc, 0);
  const std::vector<std::string> mine{"notes.txt", "my_case.yaml", "data.csv", "figures/not_a_png.txt", "x.h5"};
  fs::create_directories(out / "figures");
  auto m = manifest(out);
  for (const auto& f : mine) {
    std::ofstream(out / f) << "mine\n";
    m["files"].push_back(f);
  }
  std::ofstream(out / ".granflow_run.json") << m.dump();
  const RunResult r = s.run(out, {"--overwrite"});
  ASSERT_EQ(r.rc, 0) << r.out;
  for (const auto& f : mine) EXPECT_EQ(slurp(out / f), "mine\n") << f << " was deleted or changed";
}

TEST(RunFolder, OutputNamesAreExactlyWhatGranflowWrites) {
  for (const std::string n : {"summary.json", "monitors.csv", "fields_000012.h5", "fields_000003.r1of4.h5",
                              "mesh.r0of2.h5", "checkpoints/checkpoint_000200.h5", "checkpoints/checkpoint_1.h5.corrupt",
                              "bin/figures/snapshots.png", "bag/profiles.csv", "report.html", "case.resolved.yaml"})
    EXPECT_TRUE(granflow::is_output_name(n)) << n;
  for (const std::string n : {"notes.txt", "paper_bin.yaml", "data.csv", "x.h5", "fields_12.h5", "../summary.json",
                              "mine/summary.json", "figures/x.txt", "a/b/c/summary.json", "checkpoints/evil.sh"})
    EXPECT_FALSE(granflow::is_output_name(n)) << n;
}

TEST(RunFolder, ATamperedManifestCannotDeleteOutsideTheFolder) {
  Scratch s("tamper");
  const fs::path out = s.d / "out";
  ASSERT_EQ(s.run(out).rc, 0);
  std::ofstream(s.d / "victim.txt") << "keep me\n";
  for (const std::string& entry : std::vector<std::string>{"../victim.txt", s.d.string() + "/victim.txt", "a/../../victim.txt"}) {
    SCOPED_TRACE(entry);
    auto m = manifest(out);
    m["files"].push_back(entry);
    std::ofstream(out / ".granflow_run.json") << m.dump();
    const RunResult r = s.run(out, {"--overwrite"});
    EXPECT_EQ(r.rc, 4) << r.out;
    EXPECT_NE(r.out.find("not a valid granflow run manifest"), std::string::npos) << r.out;
    EXPECT_TRUE(fs::exists(s.d / "victim.txt"));
  }
}

TEST(RunFolder, AChainStageFolderThatIsALinkIsNotEmptied) {
  Scratch s("chain");
  const fs::path out = s.d / "chain_out";
  const fs::path outside = s.d / "elsewhere";
  fs::create_directories(out);
  fs::create_directories(outside);
  std::ofstream(outside / "summary.json") << "{\"not\": \"granflow's\"}\n";
  // A folder that passes as a run (an empty manifest) with its bin stage linked elsewhere.
  std::ofstream(out / ".granflow_run.json") << R"({"granflow_run_manifest": 1, "folders": ["bin"], "files": ["bin/summary.json"]})";
  fs::create_symlink(outside, out / "bin");
  const auto before = snapshot(outside);
  const RunResult r = run_granflow({"run", (s.d / "process_chain.yaml").string(), "--out", out.string(), "--quiet",
                                    "--no-figures", "--overwrite"},
                                   120);
  EXPECT_EQ(r.rc, 4) << r.out;
  EXPECT_NE(r.out.find("symbolic link"), std::string::npos) << r.out;
  EXPECT_EQ(snapshot(outside), before);
}

// A quote, a semicolon and $( ) in the output folder's name reach the figure script as one
// argument: nothing is run, and the figures are made in that folder.
TEST(RunFolder, AHostileFolderNameReachesTheFigureScriptAsOneArgument) {
  Scratch s("figures");
  const fs::path marker = s.d / "PWNED";
  const fs::path out = s.d / ("it's; touch " + marker.string() + "; $(touch " + marker.string() + ") '");
  const RunResult r = run_granflow({"run", (s.d / "paper_conveyor.yaml").string(), "--set", "sweep=null", "--out",
                                    out.string(), "--quiet"},
                                   300);
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_FALSE(fs::exists(marker)) << "a shell ran with the folder name";
  EXPECT_FALSE(r.out.find("figure script failed") != std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(out / "figures" / "psd_after_bends.png")) << r.out;
  // The figures are in the manifest too, so --overwrite removes them with the rest.
  const auto m = manifest(out);
  std::set<std::string> listed;
  for (const auto& f : m["files"]) listed.insert(f.get<std::string>());
  EXPECT_TRUE(listed.count("figures/psd_after_bends.png")) << m.dump();
}

// No shell anywhere in the product: no std::system, popen, or /bin/sh in src/ and kernels/, and
// no shell=True / os.system / os.popen in the figure scripts.
TEST(NoShell, TheSourcesStartNoShell) {
  const fs::path root = fs::path(GRANFLOW_CASES).parent_path();
  const std::regex cpp_bad(R"((std::system\(|[^_a-zA-Z.]system\(|popen\(|/bin/sh|"sh"\s*,\s*"-c"))");
  const std::regex py_bad(R"((shell\s*=\s*True|os\.system\s*\(|os\.popen\s*\(|commands\.getoutput))");
  int scanned = 0;
  for (const char* dir : {"src", "kernels"})
    for (const auto& e : fs::recursive_directory_iterator(root / dir)) {
      if (!e.is_regular_file()) continue;
      const std::string text = slurp(e.path());
      ++scanned;
      std::smatch m;
      EXPECT_FALSE(std::regex_search(text, m, cpp_bad)) << e.path() << " contains '" << m.str() << "'";
    }
  for (const auto& e : fs::directory_iterator(root / "cases")) {
    if (e.path().extension() != ".py") continue;
    const std::string text = slurp(e.path());
    ++scanned;
    std::smatch m;
    EXPECT_FALSE(std::regex_search(text, m, py_bad)) << e.path() << " contains '" << m.str() << "'";
  }
  EXPECT_GT(scanned, 50) << "the scan found too few files to mean anything";
  // The patterns match what they are meant to catch.
  EXPECT_TRUE(std::regex_search(std::string("  const int rc = std::system(cmd.c_str());"), cpp_bad));
  EXPECT_TRUE(std::regex_search(std::string("FILE* p = popen(cmd, \"r\");"), cpp_bad));
  EXPECT_TRUE(std::regex_search(std::string("subprocess.call(cmd, shell=True)"), py_bad));
}
