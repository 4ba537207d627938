// SPDX-License-Identifier: BSD-3-Clause
// The transport scene end to end through the CLI: outputs exist, the XDMF index references HDF5
// datasets that exist with the right sizes (as ParaView's reader will resolve them), the resolved
// case is stored in every HDF5 file, and summary.json carries the common keys.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

namespace fs = std::filesystem;

namespace {
int run(const std::string& args) {
  const int st = std::system((std::string(GRANFLOW_BINARY) + " " + args + " > /dev/null 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

long dataset_size(const fs::path& file, const std::string& path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return -1;
  long n = -1;
  const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (d >= 0) {
    const hid_t s = H5Dget_space(d);
    n = static_cast<long>(H5Sget_simple_extent_npoints(s));
    H5Sclose(s);
    H5Dclose(d);
  }
  H5Fclose(f);
  return n;
}

bool has_case_attr(const fs::path& file) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  const bool ok = H5Aexists(f, "case") > 0;
  H5Fclose(f);
  return ok;
}
}  // namespace

TEST(AdvectOutputs, XdmfReferencesResolveAndSummaryHasCommonKeys) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const fs::path out = fs::temp_directory_path() / ("granflow_advect_" + std::to_string(::getpid()));
  fs::remove_all(out);
  ASSERT_EQ(run("run " + std::string(GRANFLOW_CASES) + "/advect_box.yaml --quiet --no-figures --out " + out.string() +
                " --set mesh.cells=[24,24,1] --set time.end_s=0.25 --set time.output_interval_s=0.125"),
            0);
  for (const char* f : {"summary.json", "monitors.csv", "fields.xdmf", "mesh.h5", "case.resolved.yaml"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << "leftover temporary file " << e.path();

  std::ifstream x(out / "fields.xdmf");
  std::stringstream ss;
  ss << x.rdbuf();
  const std::string xdmf = ss.str();
  EXPECT_NE(xdmf.find("CollectionType=\"Temporal\""), std::string::npos);
  const std::regex item("Dimensions=\"([0-9 ]+)\"[^>]*Format=\"HDF\">([^:<]+):([^<]+)</DataItem>");
  int refs = 0;
  for (auto it = std::sregex_iterator(xdmf.begin(), xdmf.end(), item); it != std::sregex_iterator(); ++it) {
    std::istringstream dims((*it)[1].str());
    long expect = 1;
    for (long d; dims >> d;) expect *= d;
    const fs::path file = out / (*it)[2].str();
    EXPECT_EQ(dataset_size(file, (*it)[3].str()), expect) << (*it)[2] << ":" << (*it)[3];
    ++refs;
  }
  // 3 output times x (topology + geometry + 3 fields).
  EXPECT_EQ(refs, 3 * 5);
  EXPECT_TRUE(has_case_attr(out / "fields_000002.h5"));
  EXPECT_TRUE(has_case_attr(out / "mesh.h5"));
  EXPECT_EQ(dataset_size(out / "fields_000001.h5", "/fields/f_fine"), 24 * 24);

  nlohmann::json s;
  std::ifstream(out / "summary.json") >> s;
  for (const char* k : {"scene", "backend", "ranks", "cells", "steps", "wall_time_s", "mass_balance_rel_error"})
    EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_EQ(s["cells"], 24 * 24);
  EXPECT_LT(s["mass_balance_rel_error"].get<double>(), 1e-12);
  // The resolved case holds the defaults that were filled in.
  std::ifstream r(out / "case.resolved.yaml");
  std::stringstream rs;
  rs << r.rdbuf();
  EXPECT_NE(rs.str().find("gradient: least_squares"), std::string::npos);
  fs::remove_all(out);
}
