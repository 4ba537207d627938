// HDF5 (C API) field files and the XDMF time-series index.
#include "io/field_writer.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <type_traits>

#include "core/comm.hpp"
#include "core/error.hpp"
#include "core/partition.hpp"
#include "io/output.hpp"

namespace granflow {

namespace {

// Closes an HDF5 handle on scope exit so an error path never leaks an open file.
struct H5Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  ~H5Handle() {
    if (id >= 0) close(id);
  }
  // Closes now and reports the result (a file's close writes its last metadata, and may fail).
  herr_t close_now() {
    const herr_t e = id >= 0 ? close(id) : 0;
    id = -1;
    return e;
  }
};

void check(herr_t e, const std::string& what) {
  if (e < 0) throw OutputError(what);
}


void write_dataset(hid_t file, const std::string& name, hid_t type, const void* data, const std::vector<hsize_t>& dims,
                   const std::string& path) {
  H5Handle space{H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose};
  if (space.id < 0) throw OutputError(path + ": cannot create dataspace for " + name);
  H5Handle lcpl{H5Pcreate(H5P_LINK_CREATE), H5Pclose};
  H5Pset_create_intermediate_group(lcpl.id, 1);
  H5Handle ds{H5Dcreate2(file, name.c_str(), type, space.id, lcpl.id, H5P_DEFAULT, H5P_DEFAULT), H5Dclose};
  if (ds.id < 0) throw OutputError(path + ": cannot create dataset " + name);
  check(H5Dwrite(ds.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), path + ": cannot write " + name + " (out of memory?)");
}

void write_string_attr(hid_t obj, const std::string& name, const std::string& value, const std::string& path) {
  H5Handle type{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(type.id, value.empty() ? 1 : value.size());
  H5Handle space{H5Screate(H5S_SCALAR), H5Sclose};
  H5Handle attr{H5Acreate2(obj, name.c_str(), type.id, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose};
  if (attr.id < 0) throw OutputError(path + ": cannot create attribute " + name);
  check(H5Awrite(attr.id, type.id, value.empty() ? "" : value.c_str()), path + ": cannot write attribute " + name);
}

// XDMF cell type codes for Mixed topologies, and VTK/XDMF node order from Gmsh order.
int xdmf_code(CellShape s) {
  switch (s) {
    case CellShape::Tet: return 6;
    case CellShape::Pyramid: return 7;
    case CellShape::Prism: return 8;
    case CellShape::Hex: return 9;
  }
  return 0;
}
const char* xdmf_name(CellShape s) {
  switch (s) {
    case CellShape::Tet: return "Tetrahedron";
    case CellShape::Pyramid: return "Pyramid";
    case CellShape::Prism: return "Wedge";
    case CellShape::Hex: return "Hexahedron";
  }
  return "Mixed";
}
void push_nodes(std::vector<long long>& out, CellShape s, const Index* n) {
  if (s == CellShape::Prism) {  // VTK wedge: first triangle oriented away from the second
    const int order[6] = {0, 2, 1, 3, 5, 4};
    for (int k : order) out.push_back(n[k]);
    return;
  }
  for (int k = 0; k < shape_nodes(s); ++k) out.push_back(n[k]);
}

void with_h5_errors_silenced() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

}  // namespace

static_assert(std::is_same_v<hid_t, std::int64_t>, "write_h5_file_atomic passes hid_t as int64_t");

void write_h5_file_atomic(const std::string& path, const std::function<void(std::int64_t)>& fill, bool sync) {
  with_h5_errors_silenced();
  std::vector<unsigned char> image;
  {
    H5Handle fapl{H5Pcreate(H5P_FILE_ACCESS), H5Pclose};
    if (fapl.id < 0 || H5Pset_fapl_core(fapl.id, 1 << 20, 0) < 0)
      throw OutputError(path + ": cannot set up the in-memory HDF5 file");
    H5Handle f{H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.id), H5Fclose};
    if (f.id < 0) throw OutputError(path + ": cannot create the HDF5 file in memory");
    fill(f.id);
    check(H5Fflush(f.id, H5F_SCOPE_GLOBAL), path + ": cannot finish the HDF5 file in memory");
    const ssize_t n = H5Fget_file_image(f.id, nullptr, 0);
    if (n <= 0) throw OutputError(path + ": cannot get the HDF5 file image");
    image.resize(static_cast<std::size_t>(n));
    if (H5Fget_file_image(f.id, image.data(), image.size()) != n) throw OutputError(path + ": cannot get the HDF5 file image");
    check(f.close_now(), path + ": cannot close the in-memory HDF5 file");
  }
  const std::string tmp = temp_name(path);
  auto fail = [&](const std::string& what, int err, int fd) {
    if (fd >= 0) ::close(fd);
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw OutputError(path + ": " + what + ": " + std::strerror(err));
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int err = errno;
    throw OutputError(path + ": cannot create the file (is the folder writable?): " + std::strerror(err));
  }
  std::size_t done = 0;
  while (done < image.size()) {
    const ssize_t w = ::write(fd, image.data() + done, image.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) fail("write failed after " + std::to_string(done) + " of " + std::to_string(image.size()) + " bytes",
                     w < 0 ? errno : ENOSPC, fd);
    done += static_cast<std::size_t>(w);
  }
  if (sync && ::fsync(fd) != 0) fail("fsync failed", errno, fd);
  if (::close(fd) != 0) fail("close failed", errno, -1);
  commit_temp_file(tmp, path);
}

HostField to_host(const std::string& name, const ScalarField& f, Index n_owned) {
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), f);
  HostField out{name, std::vector<double>(h.data(), h.data() + n_owned)};
  return out;
}

std::vector<HostField> to_host(const std::string& name, const CellField& f, Index n_owned,
                               const std::vector<std::string>& class_names) {
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), f);
  std::vector<HostField> out;
  for (std::size_t k = 0; k < f.extent(1); ++k) {
    HostField hf;
    hf.name = name + "_" + (k < class_names.size() ? class_names[k] : std::to_string(k));
    hf.values.resize(n_owned);
    for (Index c = 0; c < n_owned; ++c) hf.values[c] = h(c, k);
    out.push_back(std::move(hf));
  }
  return out;
}

std::vector<HostField> gather_to_root(const std::vector<HostField>& local, const Decomposition& dec, const Comm& comm) {
  if (!comm.parallel()) return local;
  const Index no = dec.n_owned();
  std::vector<int> gid(dec.cell_gid.begin(), dec.cell_gid.begin() + no);
  const std::vector<int> all_gid = comm.gatherv(gid);
  std::vector<HostField> out;
  for (const HostField& f : local) {
    if (static_cast<Index>(f.values.size()) != no)
      throw Error("gather_to_root: field " + f.name + " has " + std::to_string(f.values.size()) + " values for " +
                  std::to_string(no) + " owned cells");
    const std::vector<double> all = comm.gatherv(f.values);
    if (!comm.root()) continue;
    HostField g{f.name, std::vector<double>(static_cast<std::size_t>(dec.n_global_cells), 0.0)};
    for (std::size_t i = 0; i < all.size(); ++i) g.values[static_cast<std::size_t>(all_gid[i])] = all[i];
    out.push_back(std::move(g));
  }
  return out;
}

FieldWriter::FieldWriter(std::string dir, const Mesh& mesh, std::string resolved_case)
    : dir_(std::move(dir)), resolved_case_(std::move(resolved_case)) {
  with_h5_errors_silenced();
  n_cells_ = mesh.n_owned;
  n_points_ = static_cast<Index>(mesh.points.size());
  bool uniform = true;
  for (Index c = 1; c < n_cells_; ++c) uniform = uniform && mesh.shapes[c] == mesh.shapes[0];
  std::vector<long long> topo;
  for (Index c = 0; c < n_cells_; ++c) {
    if (!uniform) topo.push_back(xdmf_code(mesh.shapes[c]));
    push_nodes(topo, mesh.shapes[c], &mesh.cell_nodes[mesh.cell_node_offsets[c]]);
  }
  topology_type_ = uniform ? xdmf_name(mesh.shapes[0]) : "Mixed";
  topology_len_ = static_cast<Index>(topo.size());
  std::vector<double> pts;
  pts.reserve(mesh.points.size() * 3);
  for (const auto& p : mesh.points) pts.insert(pts.end(), p.begin(), p.end());
  std::vector<double> vol(mesh.cell_volume_host.data(), mesh.cell_volume_host.data() + n_cells_);
  std::vector<int> region(n_cells_);
  {
    auto r = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.cell_region);
    for (Index c = 0; c < n_cells_; ++c) region[c] = r(c);
  }
  const std::string path = join_path(dir_, "mesh.h5");
  write_h5_file_atomic(path, [&](hid_t f) {
    write_dataset(f, "/points", H5T_NATIVE_DOUBLE, pts.data(), {static_cast<hsize_t>(n_points_), 3}, path);
    write_dataset(f, "/topology", H5T_NATIVE_LLONG, topo.data(), {static_cast<hsize_t>(topo.size())}, path);
    write_dataset(f, "/cell_volume", H5T_NATIVE_DOUBLE, vol.data(), {static_cast<hsize_t>(n_cells_)}, path);
    write_dataset(f, "/cell_region", H5T_NATIVE_INT, region.data(), {static_cast<hsize_t>(n_cells_)}, path);
    write_string_attr(f, "case", resolved_case_, path);
  }, false);
}

void FieldWriter::write(double time, const std::vector<HostField>& fields) {
  char name[64];
  std::snprintf(name, sizeof(name), "fields_%06d.h5", outputs());
  const std::string path = join_path(dir_, name);
  std::vector<std::string> names;
  write_h5_file_atomic(path, [&](hid_t f) {
    for (const auto& fld : fields) {
      if (static_cast<Index>(fld.values.size()) != n_cells_)
        throw OutputError(path + ": field " + fld.name + " has " + std::to_string(fld.values.size()) +
                          " values for " + std::to_string(n_cells_) + " cells");
      write_dataset(f, "/fields/" + fld.name, H5T_NATIVE_DOUBLE, fld.values.data(), {static_cast<hsize_t>(n_cells_)},
                    path);
      names.push_back(fld.name);
    }
    write_dataset(f, "/time", H5T_NATIVE_DOUBLE, &time, {1}, path);
    write_string_attr(f, "case", resolved_case_, path);
  }, false);
  times_.push_back(time);
  names_.push_back(names);
  write_xdmf();
}

void FieldWriter::restore_history(std::vector<double> times, std::vector<std::vector<std::string>> names) {
  if (times.size() != names.size()) throw Error("field history: times and names differ in length");
  if (dir_.empty()) throw Error("field history restored into a FieldWriter without a folder");
  times_ = std::move(times);
  names_ = std::move(names);
  write_xdmf();
}

void FieldWriter::write_xdmf() const {
  std::ostringstream x;
  x.precision(15);
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
    << "  <Grid Name=\"granflow\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < times_.size(); ++k) {
    char fname[64];
    std::snprintf(fname, sizeof(fname), "fields_%06zu.h5", k);
    x << "   <Grid Name=\"step_" << k << "\" GridType=\"Uniform\">\n"
      << "    <Time Value=\"" << times_[k] << "\"/>\n"
      << "    <Topology TopologyType=\"" << topology_type_ << "\" NumberOfElements=\"" << n_cells_ << "\">\n"
      << "     <DataItem Dimensions=\"" << topology_len_ << "\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">"
      << "mesh.h5:/topology</DataItem>\n    </Topology>\n"
      << "    <Geometry GeometryType=\"XYZ\">\n"
      << "     <DataItem Dimensions=\"" << n_points_ << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
      << "mesh.h5:/points</DataItem>\n    </Geometry>\n";
    for (const auto& n : names_[k])
      x << "    <Attribute Name=\"" << n << "\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
        << "     <DataItem Dimensions=\"" << n_cells_ << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
        << fname << ":/fields/" << n << "</DataItem>\n    </Attribute>\n";
    x << "   </Grid>\n";
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  write_text_atomic(join_path(dir_, "fields.xdmf"), x.str());
}

}  // namespace granflow
