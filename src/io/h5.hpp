// SPDX-License-Identifier: BSD-3-Clause
// The HDF5 C API helpers the checkpoint files (io/checkpoint.cpp) and the field and mesh files
// (io/field_writer.cpp) share: a handle that closes itself, a checked call, attributes and
// datasets written with a named OutputError on failure. Only io/ includes it.
#pragma once

#include <hdf5.h>

#include <string>
#include <vector>

#include "core/error.hpp"

namespace granflow::h5 {

// Closes an HDF5 handle on scope exit, so an error path never leaks an open file.
struct Handle {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id(o.id), close(o.close) { o.id = -1; }
  ~Handle() {
    if (id >= 0) close(id);
  }
  // Closes now and reports the result (a file's close writes its last metadata, and may fail).
  herr_t close_now() {
    const herr_t e = id >= 0 ? close(id) : 0;
    id = -1;
    return e;
  }
};

inline void check(herr_t e, const std::string& what) {
  if (e < 0) throw OutputError(what);
}

// HDF5 prints its own error stack unless told not to; granflow reports errors itself.
inline void silence_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// A string attribute: fixed-length for text up to 60 KiB (the shipped cases' files stay byte for
// byte what they were), variable-length beyond, where HDF5's 64 KiB object-header message would
// not hold it (a large resolved case; its bytes then live in the file's global heap).
void write_string_attr(hid_t obj, const std::string& name, const std::string& value, const std::string& path);

template <class T>
void write_scalar_attr(hid_t obj, const std::string& name, hid_t type, T v, const std::string& path) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate2(obj, name.c_str(), type, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (a.id < 0) throw OutputError(path + ": cannot create attribute " + name);
  check(H5Awrite(a.id, type, &v), path + ": cannot write attribute " + name);
}

// A dataset of `dims` (empty: a scalar) written from `data` (nothing is written for zero
// elements); with `groups` the groups in `name` ("fields/x") are created on the way. Returns the
// open dataset, for attributes.
Handle write_dataset(hid_t loc, const std::string& name, hid_t type, const void* data,
                     const std::vector<hsize_t>& dims, const std::string& path, bool groups);

}  // namespace granflow::h5
