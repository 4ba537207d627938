// SPDX-License-Identifier: BSD-3-Clause
// The hostile-input table (tests/data/hostile_inputs.yaml): malformed cases, meshes, data files
// and command lines, each run through the real binary. Every row must exit with its expected
// code (never a signal, a hang or an internal error), print a message naming the case file and
// the row's key/cell/file substrings, and leave the output folder uncreated (or, when the row
// pre-creates it, byte for byte unchanged).
#include <gtest/gtest.h>

#include <cstdlib>
#include <set>

#include "../table_runner.hpp"

using namespace granflow_tables;

namespace {

const fs::path kTable = fs::path(GRANFLOW_TEST_DATA) / "hostile_inputs.yaml";

struct Table {
  YAML::Node doc;
  std::map<std::string, Base> bases;
};

Table load() {
  Table t;
  t.doc = YAML::LoadFile(kTable.string());
  t.bases = read_bases(t.doc["bases"]);
  return t;
}

}  // namespace

// Every base case is valid as given, so each row's failure comes from its own malformation.
TEST(HostileInputs, BasesAreValid) {
  const Table t = load();
  const fs::path d = make_scratch("hostile_bases");
  const Placeholders ph{d.string()};
  for (const auto& [name, b] : t.bases) {
    const fs::path file = d / ("base_" + name + ".yaml");
    std::ofstream(file) << ph.expand(b.text);
    std::vector<std::string> args{"check", file.string()};
    for (const auto& s : b.set) args.insert(args.end(), {"--set", ph.expand(s)});
    const RunResult r = run_granflow(args);
    EXPECT_EQ(r.rc, 0) << "base " << name << " is not a valid case:\n" << r.out;
  }
  fs::remove_all(d);
}

TEST(HostileInputs, EveryRowIsRefusedCleanly) {
  const Table t = load();
  const YAML::Node rows = t.doc["cases"];
  ASSERT_TRUE(rows && rows.IsSequence());
  EXPECT_GE(rows.size(), 45u) << "the table must keep at least 40 hostile inputs";

  // Every category of hostile input must be present.
  const std::set<std::string> required{"syntax", "type", "unknown_key", "nonfinite", "size", "fractions", "geometry",
                                       "mesh_file", "mesh_cell", "memory"};
  std::set<std::string> seen, ids;
  std::set<std::string> scenes_seen;
  const fs::path d = make_scratch("hostile");
  const Placeholders ph{d.string()};
  for (const auto& row : rows) {
    const std::string id = row["id"].as<std::string>();
    SCOPED_TRACE("row " + id);
    EXPECT_TRUE(ids.insert(id).second) << "duplicate row id";
    seen.insert(row["category"].as<std::string>());
    if (row["base"]) scenes_seen.insert(row["base"].as<std::string>());

    fs::path file = d / (id + ".yaml");
    if (row["case_path"]) {
      file = ph.expand(row["case_path"].as<std::string>());
    } else {
      std::ofstream(file, std::ios::binary) << row_text(row, t.bases, ph);
    }
    const fs::path out = d / ("out_" + id);
    std::map<std::string, std::string> before;
    if (row["preexisting_out"] && row["preexisting_out"].as<bool>()) {
      fs::create_directories(out);
      std::ofstream(out / "summary.json") << "{\"previous\": true}\n";
      std::ofstream(out / "notes.txt") << "kept\n";
      before = snapshot(out);
    }
    std::vector<std::string> args{"run", file.string()};
    if (!(row["no_out_arg"] && row["no_out_arg"].as<bool>())) args.insert(args.end(), {"--out", out.string()});
    args.insert(args.end(), {"--quiet", "--no-figures"});
    const auto extra = row_sets(row, t.bases, ph);
    args.insert(args.end(), extra.begin(), extra.end());
    if (row["out_is_file"] && row["out_is_file"].as<bool>()) {
      std::ofstream(out) << "not a folder\n";
      before = {{"", slurp(out)}};
    }

    const RunResult r = run_granflow(args, 60);
    const int want = row["exit"] ? row["exit"].as<int>() : 2;
    EXPECT_FALSE(r.timed_out) << "hung (killed after 60 s):\n" << r.out;
    EXPECT_FALSE(r.signaled) << "crashed (signal " << r.rc - 128 << "):\n" << r.out;
    EXPECT_NE(r.rc, 0) << "accepted:\n" << r.out;
    EXPECT_NE(r.rc, 1) << "internal error:\n" << r.out;
    EXPECT_EQ(r.rc, want) << r.out;
    EXPECT_EQ(r.out.find("internal error"), std::string::npos) << r.out;
    const bool names_case = !(row["names_case"] && !row["names_case"].as<bool>());
    if (names_case) {
      EXPECT_NE(r.out.find(file.string()), std::string::npos) << "message lacks the case file:\n" << r.out;
    }
    for (const auto& e : strings(row["expect"])) {
      const std::string want_text = replace_all(ph.expand(e), "@CASE@", file.string());
      EXPECT_NE(r.out.find(want_text), std::string::npos) << "message lacks '" << want_text << "':\n" << r.out;
    }
    for (const auto& e : strings(row["reject"])) {  // text of a file the message must not quote
      const std::string bad = ph.expand(e);
      EXPECT_EQ(r.out.find(bad), std::string::npos) << "message quotes '" << bad << "':\n" << r.out;
    }
    if (!before.empty()) {
      if (row["out_is_file"]) {
        EXPECT_EQ(slurp(out), before.at("")) << "the file given as --out was modified";
      } else {
        EXPECT_EQ(snapshot(out), before) << "the pre-existing output folder was modified";
      }
    } else {
      EXPECT_FALSE(fs::exists(out)) << "the output folder was created";
    }
  }
  for (const auto& c : required) EXPECT_TRUE(seen.count(c)) << "no row of category " << c;
  for (const std::string s : {"advect", "advect_gmsh", "bin", "bin_gmsh", "conveyor", "bag", "chain"})
    EXPECT_TRUE(scenes_seen.count(s)) << "no row on base " << s;
  fs::remove_all(d);
}

// The KOKKOS_* environment variables Kokkos reads are checked before
// Kokkos::initialize (which aborts on them) and refused with exit 2, naming the variable and the
// allowed values; a valid setting is still accepted. (The table cannot set the environment.)
TEST(HostileInputs, KokkosEnvironmentIsChecked) {
  const fs::path d = make_scratch("hostile_env");
  const fs::path file = d / "advect.yaml";
  {
    const Table t = load();
    std::ofstream(file) << Placeholders{d.string()}.expand(t.bases.at("advect").text);
  }
  struct Row {
    const char* var;
    const char* value;
    const char* expect;
  };
  const std::vector<Row> rows{{"KOKKOS_NUM_THREADS", "x", "1..4096"},
                              {"KOKKOS_NUM_THREADS", "0", "1..4096"},
                              {"KOKKOS_NUM_THREADS", "99999999999999999999", "1..4096"},
                              {"KOKKOS_DEVICE_ID", "-1", "0..1023"},
                              {"KOKKOS_NUMA", "1e99", "1..1024"},
                              {"KOKKOS_DISABLE_WARNINGS", "maybe", "not a boolean"},
                              {"KOKKOS_MAP_DEVICE_ID_BY", "node", "random, mpi_rank"},
                              {"KOKKOS_VISIBLE_DEVICES", "0,x", "comma-separated list"}};
  for (const auto& r : rows) {
    SCOPED_TRACE(std::string(r.var) + "=" + r.value);
    ASSERT_EQ(::setenv(r.var, r.value, 1), 0);
    const RunResult res = run_granflow({"check", file.string()}, 60);
    ::unsetenv(r.var);
    EXPECT_FALSE(res.signaled) << res.out;
    EXPECT_EQ(res.rc, 2) << res.out;
    EXPECT_NE(res.out.find(std::string("environment: ") + r.var), std::string::npos) << res.out;
    EXPECT_NE(res.out.find(r.expect), std::string::npos) << res.out;
  }
  ASSERT_EQ(::setenv("KOKKOS_NUM_THREADS", "1", 1), 0);
  const RunResult ok = run_granflow({"check", file.string()}, 60);
  ::unsetenv("KOKKOS_NUM_THREADS");
  EXPECT_EQ(ok.rc, 0) << "a valid KOKKOS_NUM_THREADS was refused:\n" << ok.out;
  fs::remove_all(d);
}
