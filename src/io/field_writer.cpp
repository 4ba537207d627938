// HDF5 (C API) field files and the XDMF time-series index.
#include "io/field_writer.hpp"

#include <hdf5.h>

#include <cstdio>
#include <fstream>
#include <sstream>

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
  check(H5Dwrite(ds.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), path + ": cannot write " + name + " (disk full?)");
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
  const std::string tmp = temp_name(path);
  {
    H5Handle f{H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose};
    if (f.id < 0) throw OutputError(path + ": cannot create the HDF5 file (is the folder writable?)");
    write_dataset(f.id, "/points", H5T_NATIVE_DOUBLE, pts.data(), {static_cast<hsize_t>(n_points_), 3}, path);
    write_dataset(f.id, "/topology", H5T_NATIVE_LLONG, topo.data(), {static_cast<hsize_t>(topo.size())}, path);
    write_dataset(f.id, "/cell_volume", H5T_NATIVE_DOUBLE, vol.data(), {static_cast<hsize_t>(n_cells_)}, path);
    write_dataset(f.id, "/cell_region", H5T_NATIVE_INT, region.data(), {static_cast<hsize_t>(n_cells_)}, path);
    write_string_attr(f.id, "case", resolved_case_, path);
    check(H5Fflush(f.id, H5F_SCOPE_GLOBAL), path + ": flush failed (disk full?)");
  }
  commit_temp_file(tmp, path);
}

void FieldWriter::write(double time, const std::vector<HostField>& fields) {
  char name[64];
  std::snprintf(name, sizeof(name), "fields_%06d.h5", outputs());
  const std::string path = join_path(dir_, name);
  const std::string tmp = temp_name(path);
  std::vector<std::string> names;
  {
    H5Handle f{H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose};
    if (f.id < 0) throw OutputError(path + ": cannot create the HDF5 file (is the folder writable?)");
    for (const auto& fld : fields) {
      if (static_cast<Index>(fld.values.size()) != n_cells_)
        throw OutputError(path + ": field " + fld.name + " has " + std::to_string(fld.values.size()) +
                          " values for " + std::to_string(n_cells_) + " cells");
      write_dataset(f.id, "/fields/" + fld.name, H5T_NATIVE_DOUBLE, fld.values.data(),
                    {static_cast<hsize_t>(n_cells_)}, path);
      names.push_back(fld.name);
    }
    write_dataset(f.id, "/time", H5T_NATIVE_DOUBLE, &time, {1}, path);
    write_string_attr(f.id, "case", resolved_case_, path);
    check(H5Fflush(f.id, H5F_SCOPE_GLOBAL), path + ": flush failed (disk full?)");
  }
  commit_temp_file(tmp, path);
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
