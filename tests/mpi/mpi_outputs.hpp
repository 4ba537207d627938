// SPDX-License-Identifier: BSD-3-Clause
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
#include <regex>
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

// One dataset of an HDF5 file as `T` values (empty when the file or dataset is missing).
template <class T>
std::vector<T> read_values(const fs::path& file, const std::string& name, hid_t type) {
  std::vector<T> out;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return out;
  const hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  if (d >= 0) {
    const hid_t sp = H5Dget_space(d);
    out.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp)));
    if (H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0) out.clear();
    H5Sclose(sp);
    H5Dclose(d);
  }
  H5Fclose(f);
  return out;
}

// One output of a run in global cell order: pieces (0: one file fields_NNNNNN.h5 on mesh.h5;
// R: fields_NNNNNN.r<k>of<R>.h5 on mesh.r<k>of<R>.h5, joined through each piece's /cell_gid).
struct Output {
  int pieces = -1;  // -1: no such output
  double time = 0;
  std::map<std::string, std::vector<double>> fields;
};

inline Output read_output(const fs::path& dir, int k) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  char stem[32];
  std::snprintf(stem, sizeof(stem), "fields_%06d", k);
  Output o;
  std::vector<std::pair<fs::path, fs::path>> files;  // (fields, mesh)
  if (fs::exists(dir / (std::string(stem) + ".h5"))) {
    o.pieces = 0;
    files.push_back({dir / (std::string(stem) + ".h5"), dir / "mesh.h5"});
  } else {
    const std::regex re(std::string(stem) + "\\.r([0-9]+)of([0-9]+)\\.h5");
    for (const auto& e : fs::directory_iterator(dir)) {
      std::smatch m;
      const std::string n = e.path().filename().string();
      if (std::regex_match(n, m, re)) o.pieces = std::stoi(m[2]);
    }
    if (o.pieces < 0) return o;
    for (int r = 0; r < o.pieces; ++r) {
      const std::string piece = ".r" + std::to_string(r) + "of" + std::to_string(o.pieces) + ".h5";
      files.push_back({dir / (std::string(stem) + piece), dir / ("mesh" + piece)});
    }
  }
  std::vector<int> seen;
  for (const auto& [ff, mf] : files) {
    const auto t = read_values<double>(ff, "/time", H5T_NATIVE_DOUBLE);
    EXPECT_EQ(t.size(), 1u) << ff;
    if (t.size() == 1) o.time = t[0];
    const auto vol = read_values<double>(mf, "/cell_volume", H5T_NATIVE_DOUBLE);
    std::vector<long long> gid = read_values<long long>(mf, "/cell_gid", H5T_NATIVE_LLONG);
    if (o.pieces == 0)
      for (std::size_t c = 0; c < vol.size(); ++c) gid.push_back(static_cast<long long>(c));
    EXPECT_EQ(gid.size(), vol.size()) << mf << ": /cell_gid";
    std::vector<std::string> names;
    const hid_t f = H5Fopen(ff.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    EXPECT_GE(f, 0) << ff;
    if (f < 0) continue;
    H5Literate_by_name(f, "/fields", H5_INDEX_NAME, H5_ITER_INC, nullptr,
                       [](hid_t, const char* name, const H5L_info_t*, void* op) -> herr_t {
                         static_cast<std::vector<std::string>*>(op)->push_back(name);
                         return 0;
                       },
                       &names, H5P_DEFAULT);
    H5Fclose(f);
    for (const auto& n : names) {
      const auto v = read_values<double>(ff, "/fields/" + n, H5T_NATIVE_DOUBLE);
      EXPECT_EQ(v.size(), gid.size()) << ff << ":" << n;
      auto& g = o.fields[n];
      for (std::size_t c = 0; c < v.size() && c < gid.size(); ++c) {
        if (g.size() <= static_cast<std::size_t>(gid[c])) g.resize(static_cast<std::size_t>(gid[c]) + 1, -1e300);
        g[static_cast<std::size_t>(gid[c])] = v[c];
      }
    }
    for (long long g : gid) seen.push_back(static_cast<int>(g));
  }
  // The pieces' cells are every global cell once.
  std::sort(seen.begin(), seen.end());
  for (std::size_t i = 0; i < seen.size(); ++i)
    if (seen[i] != static_cast<int>(i)) {
      ADD_FAILURE() << dir << " output " << k << ": the pieces' cells are not every cell once (at " << i << ")";
      break;
    }
  return o;
}

// Every HDF5 reference of fields.xdmf names an existing dataset of the stated size. Returns the
// number of references; `pieces_per_output` gets, per output, its pieces (0: one uniform grid).
inline int expect_xdmf_resolves(const fs::path& dir, std::vector<int>* pieces_per_output = nullptr) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const std::string x = slurp(dir / "fields.xdmf");
  const std::regex item("<DataItem Dimensions=\"([0-9 ]+)\"[^>]*Format=\"HDF\">([^:<]+):([^<]+)</DataItem>");
  int refs = 0;
  std::map<std::string, std::map<std::string, std::vector<char>>> read;
  for (auto it = std::sregex_iterator(x.begin(), x.end(), item); it != std::sregex_iterator(); ++it) {
    std::istringstream dims((*it)[1].str());
    long long n = 1;
    for (long long d; dims >> d;) n *= d;
    const fs::path file = dir / (*it)[2].str();
    auto cached = read.find(file.string());  // every file once, however many references it has
    if (cached == read.end()) cached = read.emplace(file.string(), datasets(file)).first;
    const auto& bytes = cached->second;
    std::string ds = (*it)[3].str();
    if (!ds.empty() && ds[0] == '/') ds = ds.substr(1);
    const auto f = bytes.find(ds);
    if (f == bytes.end()) {
      ADD_FAILURE() << "fields.xdmf refers to " << file << ":" << ds << ", which does not exist";
      continue;
    }
    const std::size_t width = ds == "cell_region" ? sizeof(int) : 8;
    EXPECT_EQ(static_cast<long long>(f->second.size() / width), n) << file << ":" << ds << " size vs fields.xdmf";
    ++refs;
  }
  if (pieces_per_output) {
    pieces_per_output->clear();
    const std::regex step("<Grid Name=\"step_([0-9]+)\" GridType=\"(Uniform|Collection)\"");
    for (auto it = std::sregex_iterator(x.begin(), x.end(), step); it != std::sregex_iterator(); ++it) {
      int p = 0;
      if ((*it)[2].str() == "Collection") {
        const std::regex piece("<Grid Name=\"step_" + (*it)[1].str() + "_piece_[0-9]+\"");
        p = static_cast<int>(std::distance(std::sregex_iterator(x.begin(), x.end(), piece), std::sregex_iterator()));
      }
      pieces_per_output->push_back(p);
    }
  }
  return refs;
}

}  // namespace mpitest
