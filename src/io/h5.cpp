// SPDX-License-Identifier: BSD-3-Clause
// HDF5 helpers shared by the checkpoint and field files (see h5.hpp).
#include "io/h5.hpp"

namespace granflow::h5 {

namespace {
constexpr std::size_t kCompactStringAttr = 60 * 1024;
}

void write_string_attr(hid_t obj, const std::string& name, const std::string& value, const std::string& path) {
  const bool vlen = value.size() > kCompactStringAttr;
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.id, vlen ? H5T_VARIABLE : (value.empty() ? 1 : value.size()));
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(obj, name.c_str(), type.id, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (attr.id < 0) throw OutputError(path + ": cannot create attribute " + name);
  if (vlen) {
    const char* p = value.c_str();
    check(H5Awrite(attr.id, type.id, &p), path + ": cannot write attribute " + name);
  } else {
    check(H5Awrite(attr.id, type.id, value.empty() ? "" : value.c_str()), path + ": cannot write attribute " + name);
  }
}

Handle write_dataset(hid_t loc, const std::string& name, hid_t type, const void* data,
                     const std::vector<hsize_t>& dims, const std::string& path, bool groups) {
  Handle space(dims.empty() ? H5Screate(H5S_SCALAR)
                            : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
               H5Sclose);
  if (space.id < 0) throw OutputError(path + ": cannot create dataspace for " + name);
  Handle lcpl(groups ? H5Pcreate(H5P_LINK_CREATE) : -1, H5Pclose);
  if (groups) H5Pset_create_intermediate_group(lcpl.id, 1);
  Handle ds(H5Dcreate2(loc, name.c_str(), type, space.id, groups ? lcpl.id : H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
            H5Dclose);
  if (ds.id < 0) throw OutputError(path + ": cannot create dataset " + name);
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  if (n > 0)
    check(H5Dwrite(ds.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), path + ": cannot write " + name + " (out of memory?)");
  return ds;
}

}  // namespace granflow::h5
