// Reading what a granflow run wrote, for the MPI tests: scratch folders, every HDF5 dataset's raw
// bytes (to compare cell fields bitwise), summary.json and monitors.csv.
#pragma once

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace mpitest {

namespace fs = std::filesystem;


inline fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("granflow_mpi_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

// Raw bytes of every dataset in an HDF5 file, by path (recursing into groups).
inline std::map<std::string, std::vector<char>> datasets(const fs::path& file) {
  std::map<std::string, std::vector<char>> out;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return out;
  struct Ctx {
    std::map<std::string, std::vector<char>>* out;
  } ctx{&out};
  H5Ovisit(
      f, H5_INDEX_NAME, H5_ITER_INC,
      [](hid_t root, const char* name, const H5O_info_t* info, void* op) -> herr_t {
        if (info->type != H5O_TYPE_DATASET) return 0;
        const hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
        const hid_t t = H5Dget_type(d);
        const hid_t nt = H5Tget_native_type(t, H5T_DIR_ASCEND);
        const hid_t s = H5Dget_space(d);
        std::vector<char> bytes(static_cast<std::size_t>(H5Sget_simple_extent_npoints(s)) * H5Tget_size(nt));
        H5Dread(d, nt, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
        (*static_cast<Ctx*>(op)->out)[name] = std::move(bytes);
        H5Sclose(s);
        H5Tclose(nt);
        H5Tclose(t);
        H5Dclose(d);
        return 0;
      },
      &ctx
#if H5_VERSION_GE(1, 12, 0)
      ,
      H5O_INFO_BASIC
#endif
  );
  H5Fclose(f);
  return out;
}

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline nlohmann::json summary(const fs::path& dir) { return nlohmann::json::parse(slurp(dir / "summary.json")); }

inline std::vector<std::vector<double>> monitor_rows(const fs::path& dir) {
  std::ifstream in(dir / "monitors.csv");
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) r.push_back(std::stod(c));
    rows.push_back(r);
  }
  return rows;
}

inline bool close_rel(double a, double b, double tol) { return std::fabs(a - b) <= tol * std::max(std::fabs(a), std::fabs(b)); }

// Every .h5 file of `ref` exists in `out` with the same datasets, byte for byte, and fields.xdmf
// is the same text. Returns the number of datasets compared.
inline int expect_same_field_files(const fs::path& ref, const fs::path& out) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  int compared = 0;
  for (const auto& e : fs::directory_iterator(ref)) {
    if (e.path().extension() != ".h5") continue;
    const fs::path f = e.path().filename();
    const auto a = datasets(ref / f), b = datasets(out / f);
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_EQ(a.size(), b.size()) << f;
    for (const auto& [name, bytes] : a) {
      const auto it = b.find(name);
      if (it == b.end()) {
        ADD_FAILURE() << f << ":" << name << " missing";
        continue;
      }
      EXPECT_TRUE(bytes == it->second) << f << ":" << name << " differs from the 1-rank run";
      ++compared;
    }
  }
  EXPECT_EQ(slurp(out / "fields.xdmf"), slurp(ref / "fields.xdmf"));
  return compared;
}

}  // namespace mpitest
