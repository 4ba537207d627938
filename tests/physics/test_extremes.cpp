// SPDX-License-Identifier: BSD-3-Clause
// The extremes table (tests/data/extremes.yaml): every scene at the edges of its parameter space,
// run through the real binary at small resolutions. A row either completes with bounded,
// conservative figures in summary.json (`outcome: bounded_conservative`, with the row's checks),
// or is refused with its exit code and a message (`outcome: refused`). One gtest per row, so ctest
// runs them in parallel and names the failing case.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <iostream>
#include <set>

#include "../table_runner.hpp"

using namespace granflow_tables;
using Json = nlohmann::json;

namespace {

const fs::path kTable = fs::path(GRANFLOW_TEST_DATA) / "extremes.yaml";

const YAML::Node& table() {
  static const YAML::Node doc = YAML::LoadFile(kTable.string());
  return doc;
}

std::vector<std::string> row_ids() {
  std::vector<std::string> ids;
  for (const auto& r : table()["cases"]) ids.push_back(r["id"].as<std::string>());
  return ids;
}

YAML::Node row_of(const std::string& id) {
  for (const auto& r : table()["cases"])
    if (r["id"].as<std::string>() == id) return r;
  throw std::runtime_error("no row " + id);
}

// "a.b.0.c" into the summary; null if absent.
const Json* lookup(const Json& j, const std::string& path) {
  const Json* cur = &j;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) {
    if (cur->is_array()) {
      const std::size_t i = std::stoul(p);
      if (i >= cur->size()) return nullptr;
      cur = &(*cur)[i];
    } else if (cur->is_object() && cur->contains(p)) {
      cur = &(*cur)[p];
    } else {
      return nullptr;
    }
  }
  return cur;
}

class Extremes : public ::testing::TestWithParam<std::string> {};

}  // namespace

TEST(ExtremesTable, ListsEveryKindOfExtreme) {
  // The kinds of extreme the table covers; each must have at least one row.
  const std::set<std::string> required{"cfl",        "empty_next_to_full", "zero_mass_class", "size_ratio",
                                       "zero_shear", "diffusivity",        "aspect_ratio",    "volume_ratio",
                                       "saltation",  "air_velocity_60",    "caking_dt",       "caking_30_days"};
  std::set<std::string> seen;
  for (const auto& r : table()["cases"]) seen.insert(r["category"].as<std::string>());
  for (const auto& c : required) EXPECT_TRUE(seen.count(c)) << "no extremes row for " << c;
}

TEST_P(Extremes, Row) {
  const YAML::Node row = row_of(GetParam());
  const std::map<std::string, Base> bases = read_bases(table()["bases"]);
  const fs::path d = make_scratch("extremes_" + GetParam());
  const Placeholders ph{d.string()};
  const fs::path file = d / (GetParam() + ".yaml");
  std::ofstream(file) << row_text(row, bases, ph);
  const fs::path out = d / "out";
  std::vector<std::string> args{"run", file.string(), "--out", out.string(), "--quiet", "--no-figures"};
  const auto extra = row_sets(row, bases, ph);
  args.insert(args.end(), extra.begin(), extra.end());

  const auto t0 = std::chrono::steady_clock::now();
  const RunResult r = run_granflow(args, 300);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "[extremes] " << GetParam() << ": exit " << r.rc << " in " << wall << " s\n";
  ASSERT_FALSE(r.timed_out) << "hung:\n" << r.out;
  ASSERT_FALSE(r.signaled) << "crashed:\n" << r.out;
  EXPECT_EQ(r.out.find("internal error"), std::string::npos) << r.out;
  for (const auto& e : strings(row["expect"]))
    EXPECT_NE(r.out.find(ph.expand(e)), std::string::npos) << "output lacks '" << e << "':\n" << r.out;

  const std::string outcome = row["outcome"].as<std::string>();
  if (outcome == "refused") {
    EXPECT_EQ(r.rc, row["exit"] ? row["exit"].as<int>() : 2) << r.out;
    EXPECT_NE(r.out.find(file.string()), std::string::npos) << "message lacks the case file:\n" << r.out;
    if (r.rc == 2) {
      EXPECT_FALSE(fs::exists(out)) << "an input error left an output folder";
    }
  } else {
    ASSERT_EQ(outcome, "bounded_conservative");
    ASSERT_EQ(r.rc, 0) << r.out;
    const Json s = Json::parse(slurp(out / "summary.json"));
    const double tol = row["mass_tol"] ? row["mass_tol"].as<double>() : 1e-9;
    ASSERT_TRUE(s.contains("mass_balance_rel_error"));
    EXPECT_LE(s["mass_balance_rel_error"].get<double>(), tol) << s.dump(2);
    if (row["checks"])
      for (const auto& kv : row["checks"]) {
        const std::string key = kv.first.as<std::string>();
        const Json* v = lookup(s, key);
        ASSERT_TRUE(v && v->is_number()) << "summary has no number '" << key << "':\n" << s.dump(2);
        const double x = v->get<double>();
        EXPECT_TRUE(std::isfinite(x)) << key;
        // A bound is a number or the name of another summary figure (e.g. max: phi_max).
        auto bound = [&](const YAML::Node& b) {
          if (b.IsScalar()) {
            try {
              return b.as<double>();
            } catch (const YAML::Exception&) {
              const Json* o = lookup(s, b.as<std::string>());
              if (o && o->is_number()) return o->get<double>();
              ADD_FAILURE() << "bound '" << b.as<std::string>() << "' is not a summary figure";
            }
          }
          return std::nan("");
        };
        if (kv.second["min"]) {
          EXPECT_GE(x, bound(kv.second["min"])) << key << " in " << GetParam();
        }
        if (kv.second["max"]) {
          EXPECT_LE(x, bound(kv.second["max"])) << key << " in " << GetParam();
        }
      }
  }
  fs::remove_all(d);
}

INSTANTIATE_TEST_SUITE_P(Table, Extremes, ::testing::ValuesIn(row_ids()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });
