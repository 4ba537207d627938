// SPDX-License-Identifier: BSD-3-Clause
// Shared by the table-driven tests (tests/data/hostile_inputs.yaml, tests/data/extremes.yaml):
// base cases, the edits a row applies to one, a scratch folder that can resolve the case's
// relative paths, and running the real binary with a time limit. Header-only; test sources only.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/process.hpp"

namespace granflow_tables {

namespace fs = std::filesystem;

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string replace_all(std::string s, const std::string& a, const std::string& b) {
  for (std::size_t i = s.find(a); i != std::string::npos; i = s.find(a, i + b.size())) s.replace(i, a.size(), b);
  return s;
}

// Placeholders a table may use in texts, --set values, paths and expected messages.
struct Placeholders {
  std::string scratch;
  std::string expand(std::string s) const {
    s = replace_all(s, "@DATA@", GRANFLOW_TEST_DATA);
    s = replace_all(s, "@CASES@", GRANFLOW_CASES);
    return replace_all(s, "@SCRATCH@", scratch);
  }
};

struct RunResult {
  int rc = 0;           // exit status, or 128 + signal
  bool signaled = false;
  bool timed_out = false;
  std::string out;      // stdout and stderr together
};

// Runs `granflow <args>` (no shell: an argument vector) with a time limit; a hang counts as a
// failure of the row, not of the suite.
inline RunResult run_granflow(const std::vector<std::string>& args, int limit_s = 120) {
  granflow::ProcessOptions opt;
  opt.timeout_s = limit_s;
  opt.max_output = 4u << 20;
  const granflow::ProcessResult p = granflow::run_program(GRANFLOW_BINARY, args, opt);
  if (!p.start_error.empty()) throw std::runtime_error(std::string("cannot start ") + GRANFLOW_BINARY + ": " + p.start_error);
  RunResult r;
  r.out = p.output;
  if (p.timed_out) {
    r.timed_out = true;
    r.rc = 124;
  } else if (p.signal != 0) {
    r.signaled = true;
    r.rc = 128 + p.signal;
  } else {
    r.rc = p.exit_code;
  }
  return r;
}

// A small valid advect case (an 8 x 8 x 1 box, two classes, 0.05 s) for tests that need a run
// that finishes at once.
inline const char* const kSmallAdvectCase = R"(scene: advect
classes:
  - {name: fine, diameter_m: 2.6e-3}
  - {name: coarse, diameter_m: 5.2e-3}
mesh: {type: box, cells: [8, 8, 1], lower: [0, 0, 0], upper: [1, 1, 0.125]}
velocity: {type: uniform, value_m_s: [1.0, 0.0, 0.0]}
initial:
  background: [0.1, 0.2]
boundaries:
  xmin: {type: inflow, fractions: [0.2, 0.2]}
  xmax: {type: outflow}
time: {end_s: 0.05, output_interval_s: 0.05}
)";

// A base case: its text (inline, or a file under cases/) and --set overrides every row inherits.
struct Base {
  std::string text;
  std::vector<std::string> set;
};

inline std::vector<std::string> strings(const YAML::Node& n) {
  std::vector<std::string> v;
  if (!n) return v;
  if (n.IsScalar()) return {n.as<std::string>()};
  for (const auto& x : n) v.push_back(x.as<std::string>());
  return v;
}

inline std::map<std::string, Base> read_bases(const YAML::Node& bases) {
  std::map<std::string, Base> out;
  for (const auto& kv : bases) {
    Base b;
    const YAML::Node n = kv.second;
    if (n["text"]) b.text = n["text"].as<std::string>();
    else b.text = slurp(fs::path(GRANFLOW_CASES) / n["file"].as<std::string>());
    b.set = strings(n["set"]);
    out[kv.first.as<std::string>()] = b;
  }
  return out;
}

// A scratch folder holding links to everything in cases/, so a case written there resolves the
// shipped relative paths (materials/, data/, the chain's stage cases) like the original.
inline fs::path make_scratch(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("granflow_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  for (const auto& e : fs::directory_iterator(GRANFLOW_CASES)) {
    const std::string n = e.path().filename().string();
    if (n == "out" || n.rfind("out_", 0) == 0) continue;
    fs::create_symlink(e.path(), d / n);
  }
  return d;
}

// The case text of a row: `text` (whole file), or the base's text with `replace` pairs (each must
// match), `remove` snippets and `append` applied in that order.
inline std::string row_text(const YAML::Node& row, const std::map<std::string, Base>& bases, const Placeholders& ph) {
  if (row["text"]) return ph.expand(row["text"].as<std::string>());
  const std::string base = row["base"].as<std::string>();
  const auto it = bases.find(base);
  if (it == bases.end()) throw std::runtime_error("unknown base '" + base + "'");
  std::string t = it->second.text;
  if (row["replace"])
    for (const auto& pr : row["replace"]) {
      const std::string a = pr[0].as<std::string>(), b = pr[1].as<std::string>();
      const auto i = t.find(a);
      if (i == std::string::npos) throw std::runtime_error("replace: '" + a + "' is not in base " + base);
      t.replace(i, a.size(), b);
    }
  for (const auto& s : strings(row["remove"])) {
    const auto i = t.find(s);
    if (i == std::string::npos) throw std::runtime_error("remove: '" + s + "' is not in base " + base);
    t.erase(i, s.size());
  }
  if (row["append"]) t += row["append"].as<std::string>();
  return ph.expand(t);
}

// The --set arguments of a row: the base's, then the row's.
inline std::vector<std::string> row_sets(const YAML::Node& row, const std::map<std::string, Base>& bases,
                                         const Placeholders& ph) {
  std::vector<std::string> args;
  if (row["base"]) {
    const auto it = bases.find(row["base"].as<std::string>());
    if (it != bases.end())
      for (const auto& s : it->second.set) args.insert(args.end(), {"--set", ph.expand(s)});
  }
  for (const auto& s : strings(row["set"])) args.insert(args.end(), {"--set", ph.expand(s)});
  for (const auto& s : strings(row["args"])) args.push_back(ph.expand(s));
  return args;
}

// Every file under a folder with its contents, to show a pre-existing output folder is untouched.
inline std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> m;
  if (!fs::exists(dir)) return m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    m[fs::relative(e.path(), dir).string()] = e.is_regular_file() ? slurp(e.path()) : std::string("<dir>");
  return m;
}

}  // namespace granflow_tables
