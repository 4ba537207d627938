// SPDX-License-Identifier: BSD-3-Clause
// HDF5 (C API) field files and the XDMF time-series index.
#include "io/field_writer.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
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
#include "io/h5.hpp"
#include "io/output.hpp"

namespace granflow {

namespace {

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
// The XDMF topology type of a cell type code (0: Mixed).
const char* xdmf_type_name(int code) {
  switch (code) {
    case 6: return "Tetrahedron";
    case 7: return "Pyramid";
    case 8: return "Wedge";
    case 9: return "Hexahedron";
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


}  // namespace

static_assert(std::is_same_v<hid_t, std::int64_t>, "write_h5_file_atomic passes hid_t as int64_t");

void write_h5_file_atomic(const std::string& path, const std::function<void(std::int64_t)>& fill, bool sync) {
  h5::silence_errors();
  std::vector<unsigned char> image;
  {
    h5::Handle fapl{H5Pcreate(H5P_FILE_ACCESS), H5Pclose};
    if (fapl.id < 0 || H5Pset_fapl_core(fapl.id, 1 << 20, 0) < 0)
      throw OutputError(path + ": cannot set up the in-memory HDF5 file");
    h5::Handle f{H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.id), H5Fclose};
    if (f.id < 0) throw OutputError(path + ": cannot create the HDF5 file in memory");
    fill(f.id);
    h5::check(H5Fflush(f.id, H5F_SCOPE_GLOBAL), path + ": cannot finish the HDF5 file in memory");
    const ssize_t n = H5Fget_file_image(f.id, nullptr, 0);
    if (n <= 0) throw OutputError(path + ": cannot get the HDF5 file image");
    image.resize(static_cast<std::size_t>(n));
    if (H5Fget_file_image(f.id, image.data(), image.size()) != n) throw OutputError(path + ": cannot get the HDF5 file image");
    h5::check(f.close_now(), path + ": cannot close the in-memory HDF5 file");
  }
  write_bytes_atomic(path, image.data(), image.size(), sync);  // never through a link; checked writes
  record_output(path);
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

namespace {

std::string mesh_file(int piece, int pieces) {
  return pieces == 0 ? std::string("mesh.h5") : "mesh.r" + std::to_string(piece) + "of" + std::to_string(pieces) + ".h5";
}
std::string field_file(int output, int piece, int pieces) {
  char name[64];
  if (pieces == 0)
    std::snprintf(name, sizeof(name), "fields_%06d.h5", output);
  else
    std::snprintf(name, sizeof(name), "fields_%06d.r%dof%d.h5", output, piece, pieces);
  return name;
}

// Writes a mesh file of the first `n_cells` cells of `mesh`. `compact`: only the points those
// cells use, renumbered in first-use order (a rank's piece; its ghosts' points are left out);
// otherwise every point of the mesh in its order (the whole mesh: the 1-rank file). `gid`, when
// given, is written as /cell_gid (the global id of each cell).
FieldWriter::Grid write_mesh_file(const std::string& path, const Mesh& mesh, Index n_cells, bool compact,
                                  const std::vector<long long>* gid, const std::string& resolved_case) {
  FieldWriter::Grid g;
  g.cells = n_cells;
  bool uniform = true;
  for (Index c = 1; c < n_cells; ++c) uniform = uniform && mesh.shapes[c] == mesh.shapes[0];
  g.cell_type = uniform && n_cells > 0 ? xdmf_code(mesh.shapes[0]) : 0;
  std::vector<long long> topo;
  std::vector<Index> point_of;
  std::vector<double> pts;
  if (compact) point_of.assign(mesh.points.size(), -1);
  Index used = 0;
  for (Index c = 0; c < n_cells; ++c) {
    if (!uniform) topo.push_back(xdmf_code(mesh.shapes[c]));
    const Index* n = &mesh.cell_nodes[mesh.cell_node_offsets[c]];
    if (!compact) {
      push_nodes(topo, mesh.shapes[c], n);
      continue;
    }
    std::vector<Index> local(static_cast<std::size_t>(shape_nodes(mesh.shapes[c])));
    for (std::size_t k = 0; k < local.size(); ++k) {
      Index& p = point_of[static_cast<std::size_t>(n[k])];
      if (p < 0) {
        p = used++;
        pts.insert(pts.end(), mesh.points[n[k]].begin(), mesh.points[n[k]].end());
      }
      local[k] = p;
    }
    push_nodes(topo, mesh.shapes[c], local.data());
  }
  if (!compact) {
    pts.reserve(mesh.points.size() * 3);
    for (const auto& p : mesh.points) pts.insert(pts.end(), p.begin(), p.end());
  }
  g.topology_len = static_cast<long long>(topo.size());
  g.points = static_cast<long long>(pts.size() / 3);
  std::vector<double> vol(mesh.cell_volume_host.data(), mesh.cell_volume_host.data() + n_cells);
  std::vector<int> region(static_cast<std::size_t>(n_cells));
  {
    auto r = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.cell_region);
    for (Index c = 0; c < n_cells; ++c) region[c] = r(c);
  }
  write_h5_file_atomic(path, [&](hid_t f) {
    h5::write_dataset(f, "/points", H5T_NATIVE_DOUBLE, pts.data(), {static_cast<hsize_t>(g.points), 3}, path, /*groups=*/true);
    h5::write_dataset(f, "/topology", H5T_NATIVE_LLONG, topo.data(), {static_cast<hsize_t>(topo.size())}, path, /*groups=*/true);
    h5::write_dataset(f, "/cell_volume", H5T_NATIVE_DOUBLE, vol.data(), {static_cast<hsize_t>(n_cells)}, path, /*groups=*/true);
    h5::write_dataset(f, "/cell_region", H5T_NATIVE_INT, region.data(), {static_cast<hsize_t>(n_cells)}, path, /*groups=*/true);
    if (gid) h5::write_dataset(f, "/cell_gid", H5T_NATIVE_LLONG, gid->data(), {static_cast<hsize_t>(gid->size())}, path, /*groups=*/true);
    h5::write_string_attr(f, "case", resolved_case, path);
    h5::write_scalar_attr<int>(f, "xdmf_cell_type", H5T_NATIVE_INT, g.cell_type, path);
  }, false);
  return g;
}

// The grid of a mesh file written earlier (a restart's outputs of another piece count).
FieldWriter::Grid read_mesh_grid(const std::string& path) {
  h5::silence_errors();
  auto fail = [&](const std::string& what) {
    return OutputError(path + ": " + what + " (the mesh of an earlier output, needed for fields.xdmf)");
  };
  h5::Handle f{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  if (f.id < 0) throw fail("cannot open");
  auto dims = [&](const char* name) {
    h5::Handle d{H5Dopen2(f.id, name, H5P_DEFAULT), H5Dclose};
    if (d.id < 0) throw fail(std::string("no dataset ") + name);
    h5::Handle sp{H5Dget_space(d.id), H5Sclose};
    hsize_t n[2] = {0, 0};
    if (H5Sget_simple_extent_dims(sp.id, n, nullptr) < 0) throw fail(std::string("cannot read ") + name);
    return n[0];
  };
  FieldWriter::Grid g;
  g.cells = static_cast<Index>(dims("/cell_volume"));
  g.points = static_cast<long long>(dims("/points"));
  g.topology_len = static_cast<long long>(dims("/topology"));
  h5::Handle attr{H5Aopen(f.id, "xdmf_cell_type", H5P_DEFAULT), H5Aclose};
  if (attr.id < 0 || H5Aread(attr.id, H5T_NATIVE_INT, &g.cell_type) < 0)
    throw fail("no xdmf_cell_type attribute (written by an older granflow: continue with --field-files gathered)");
  return g;
}

// /cell_gid of a piece mesh written earlier (empty when it is missing or unreadable).
std::vector<long long> read_cell_gid(const std::string& path) {
  h5::silence_errors();
  std::vector<long long> gid;
  h5::Handle f{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  if (f.id < 0) return gid;
  h5::Handle d{H5Dopen2(f.id, "/cell_gid", H5P_DEFAULT), H5Dclose};
  if (d.id < 0) return gid;
  h5::Handle sp{H5Dget_space(d.id), H5Sclose};
  gid.resize(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp.id)));
  if (H5Dread(d.id, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, gid.data()) < 0) gid.clear();
  return gid;
}

// The failure message agreed by all ranks: empty when no rank failed, else the lowest failing
// rank's. One rank (or no Comm): its own.
std::string agreed_failure(const Comm* comm, const std::string& err) {
  if (!comm || !comm->parallel()) return err;
  if (!comm->any(!err.empty())) return std::string();
  const int first = static_cast<int>(comm->min(err.empty() ? 1e9 : static_cast<double>(comm->rank())));
  std::string msg = err;
  comm->bcast(msg, first);
  return msg;
}

[[noreturn]] void throw_agreed(const Comm* comm, const std::string& msg) {
  if (comm && comm->parallel()) throw SharedOutputError(msg);
  throw OutputError(msg);
}

}  // namespace

FieldWriter::FieldWriter(std::string dir, const Mesh& mesh, std::string resolved_case)
    : dir_(std::move(dir)), resolved_case_(std::move(resolved_case)) {
  h5::silence_errors();
  grids_[0] = {write_mesh_file(join_path(dir_, "mesh.h5"), mesh, mesh.n_owned, false, nullptr, resolved_case_)};
}

FieldWriter::FieldWriter(std::string dir, const Mesh& local, const Mesh* global, std::string resolved_case,
                         const Comm& comm, const Decomposition& dec, FieldFiles files)
    : dir_(std::move(dir)), resolved_case_(std::move(resolved_case)), comm_(&comm), dec_(&dec), files_(files),
      root_(comm.root()) {
  h5::silence_errors();
  if (files_ == FieldFiles::PerRank) {
    // Written with the first output, or found in place by restore_history: a restart must not
    // overwrite the piece meshes of earlier outputs.
    local_ = &local;
    mesh_pending_ = true;
    return;
  }
  std::string err;
  Grid g;
  try {
    if (root_) {
      const Mesh& whole = comm.parallel() ? *global : local;
      g = write_mesh_file(join_path(dir_, "mesh.h5"), whole, whole.n_owned, false, nullptr, resolved_case_);
    }
  } catch (const OutputError& e) {
    err = e.what();
  }
  err = agreed_failure(comm_, err);
  if (!err.empty()) throw_agreed(comm_, err);
  if (root_) grids_[0] = {g};
}

void FieldWriter::write_mesh_pieces() {
  const Comm& comm = *comm_;
  const std::string path = join_path(dir_, mesh_file(comm.rank(), comm.size()));
  std::string err;
  Grid g;
  try {
    const Index no = local_->n_owned;
    std::vector<long long> gid(dec_->cell_gid.begin(), dec_->cell_gid.begin() + no);
    g = write_mesh_file(path, *local_, no, true, &gid, resolved_case_);
  } catch (const OutputError& e) {
    err = e.what();
  }
  err = agreed_failure(comm_, err);
  if (!err.empty()) {
    std::error_code ec;
    std::filesystem::remove(path, ec);
    throw_agreed(comm_, err);
  }
  // Rank 0 indexes every piece: gather the grid sizes (as doubles: exact far beyond 2^31).
  const std::vector<double> mine{static_cast<double>(g.cell_type), static_cast<double>(g.cells),
                                 static_cast<double>(g.topology_len), static_cast<double>(g.points)};
  const std::vector<double> all = comm.parallel() ? comm.gatherv(mine) : mine;
  if (root_) {
    std::vector<Grid> pieces;
    for (std::size_t k = 0; k + 3 < all.size(); k += 4)
      pieces.push_back({static_cast<int>(all[k]), static_cast<Index>(all[k + 1]), static_cast<long long>(all[k + 2]),
                        static_cast<long long>(all[k + 3])});
    grids_[comm.size()] = pieces;
  }
  mesh_pending_ = false;
}

void FieldWriter::write(double time, const std::vector<HostField>& fields) {
  if (mesh_pending_) write_mesh_pieces();
  const int output = outputs();
  const bool per_rank = comm_ && files_ == FieldFiles::PerRank;
  const int pieces = per_rank ? comm_->size() : 0;
  const int piece = per_rank ? comm_->rank() : 0;
  std::vector<HostField> gathered;
  if (comm_ && !per_rank && comm_->parallel()) gathered = gather_to_root(fields, *dec_, *comm_);
  const std::vector<HostField>& out = comm_ && !per_rank && comm_->parallel() ? gathered : fields;
  const bool writes = per_rank || root_;
  const std::string path = join_path(dir_, field_file(output, piece, pieces));
  const Index n_cells = per_rank ? dec_->n_owned() : (root_ ? grids_.at(0)[0].cells : 0);
  std::vector<std::string> names;
  for (const auto& fld : fields) names.push_back(fld.name);
  std::string err;
  bool written = false;
  if (writes) {
    try {
      write_h5_file_atomic(path, [&](hid_t f) {
        for (const auto& fld : out) {
          if (static_cast<Index>(fld.values.size()) != n_cells)
            throw OutputError(path + ": field " + fld.name + " has " + std::to_string(fld.values.size()) +
                              " values for " + std::to_string(n_cells) + " cells");
          h5::write_dataset(f, "/fields/" + fld.name, H5T_NATIVE_DOUBLE, fld.values.data(),
                            {static_cast<hsize_t>(n_cells)}, path, /*groups=*/true);
        }
        h5::write_dataset(f, "/time", H5T_NATIVE_DOUBLE, &time, {1}, path, /*groups=*/true);
        h5::write_string_attr(f, "case", resolved_case_, path);
      }, false);
      written = true;
    } catch (const OutputError& e) {
      err = e.what();
    }
  }
  err = agreed_failure(comm_, err);
  if (!err.empty()) {
    std::error_code ec;
    if (written) std::filesystem::remove(path, ec);  // no output is left half there: all pieces or none
    throw_agreed(comm_, err);
  }
  times_.push_back(time);
  names_.push_back(names);
  pieces_.push_back(pieces);
  try {
    if (root_) write_xdmf();
  } catch (const OutputError& e) {
    err = e.what();
  }
  err = agreed_failure(comm_, err);
  if (!err.empty()) throw_agreed(comm_, err);
}

void FieldWriter::restore_history(std::vector<double> times, std::vector<std::vector<std::string>> names,
                                  std::vector<int> pieces) {
  if (times.size() != names.size()) throw Error("field history: times and names differ in length");
  if (pieces.empty()) pieces.assign(times.size(), 0);  // a history from before per-rank pieces
  if (pieces.size() != times.size()) throw Error("field history: times and piece counts differ in length");
  if (dir_.empty()) throw Error("field history restored into a FieldWriter without a folder");
  times_ = std::move(times);
  names_ = std::move(names);
  pieces_ = std::move(pieces);
  std::string err;
  if (mesh_pending_ && std::find(pieces_.begin(), pieces_.end(), comm_->size()) != pieces_.end()) {
    // Earlier outputs on this rank count use the piece meshes in place: keep them if they hold
    // this run's cells (the same partition), else they cannot be replaced.
    const std::string path = join_path(dir_, mesh_file(comm_->rank(), comm_->size()));
    const std::vector<long long> have = read_cell_gid(path);
    const Index no = dec_->n_owned();
    const bool same = static_cast<Index>(have.size()) == no &&
                      std::equal(have.begin(), have.end(), dec_->cell_gid.begin(),
                                 [](long long a, Index b) { return a == static_cast<long long>(b); });
    if (!same)
      err = path + ": the earlier outputs on " + std::to_string(comm_->size()) +
            " ranks were written with another partition of the cells than this run's (another GRANFLOW_PARTITION "
            "or METIS version?), and their piece meshes cannot be replaced: restart on another rank count, or with "
            "--field-files gathered";
    err = agreed_failure(comm_, err);
    if (!err.empty()) throw_agreed(comm_, err);
    mesh_pending_ = false;
  }
  if (root_) {
    try {
      // Field files of later outputs (any piece count): the continued run writes its own.
      std::error_code ec;
      for (const auto& e : std::filesystem::directory_iterator(dir_, ec)) {
        const std::string n = e.path().filename().string();
        int k = -1;
        const bool field_file = n.rfind("fields_", 0) == 0 && n.size() > 16 && n.compare(n.size() - 3, 3, ".h5") == 0;
        if (field_file && std::sscanf(n.c_str() + 7, "%6d", &k) == 1 && k >= static_cast<int>(times_.size())) {
          remove_output(e.path().string());  // only what a run wrote (the folder's manifest lists it)
        }
      }
      for (int p : pieces_) load_grids(p);
      write_xdmf();
    } catch (const OutputError& e) {
      err = e.what();
    }
  }
  err = agreed_failure(comm_, err);
  if (!err.empty()) throw_agreed(comm_, err);
}

void FieldWriter::load_grids(int pieces) {
  if (grids_.count(pieces)) return;
  std::vector<Grid> g;
  for (int k = 0; k < std::max(pieces, 1); ++k) g.push_back(read_mesh_grid(join_path(dir_, mesh_file(k, pieces))));
  grids_[pieces] = g;
}

void FieldWriter::write_xdmf() {
  std::ostringstream x;
  x.precision(15);
  auto uniform = [&](const std::string& indent, const std::string& name, const Grid& g, const std::string& mesh,
                     const std::string& fields, const std::vector<std::string>& names, const double* time) {
    x << indent << "<Grid Name=\"" << name << "\" GridType=\"Uniform\">\n";
    if (time) x << indent << " <Time Value=\"" << *time << "\"/>\n";
    x << indent << " <Topology TopologyType=\"" << xdmf_type_name(g.cell_type)
      << "\" NumberOfElements=\"" << g.cells << "\">\n"
      << indent << "  <DataItem Dimensions=\"" << g.topology_len << "\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">"
      << mesh << ":/topology</DataItem>\n" << indent << " </Topology>\n"
      << indent << " <Geometry GeometryType=\"XYZ\">\n"
      << indent << "  <DataItem Dimensions=\"" << g.points << " 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
      << mesh << ":/points</DataItem>\n" << indent << " </Geometry>\n";
    for (const auto& n : names)
      x << indent << " <Attribute Name=\"" << n << "\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
        << indent << "  <DataItem Dimensions=\"" << g.cells << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">"
        << fields << ":/fields/" << n << "</DataItem>\n" << indent << " </Attribute>\n";
    x << indent << "</Grid>\n";
  };
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
    << "  <Grid Name=\"granflow\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < times_.size(); ++k) {
    const int p = pieces_[k];
    const std::string step = "step_" + std::to_string(k);
    const std::vector<Grid>& g = grids_.at(p);
    if (p == 0) {
      uniform("   ", step, g[0], mesh_file(0, 0), field_file(static_cast<int>(k), 0, 0), names_[k], &times_[k]);
      continue;
    }
    // One output of R pieces: a spatial collection (its time applies to every piece).
    x << "   <Grid Name=\"" << step << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "    <Time Value=\"" << times_[k] << "\"/>\n";
    for (int r = 0; r < p; ++r) {
      uniform("    ", step + "_piece_" + std::to_string(r), g[static_cast<std::size_t>(r)], mesh_file(r, p),
              field_file(static_cast<int>(k), r, p), names_[k], nullptr);
      // Pieces other ranks wrote: the run folder's manifest lists them too (rank 0 keeps it).
      record_output(join_path(dir_, mesh_file(r, p)));
      record_output(join_path(dir_, field_file(static_cast<int>(k), r, p)));
    }
    x << "   </Grid>\n";
  }
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  write_text_atomic(join_path(dir_, "fields.xdmf"), x.str());
}

std::string read_string_attribute(const std::string& path, const std::string& name) {
  h5::silence_errors();
  h5::Handle f{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  if (f.id < 0) throw OutputError(path + ": cannot open the HDF5 file");
  if (H5Aexists(f.id, name.c_str()) <= 0) throw OutputError(path + ": no attribute " + name);
  h5::Handle attr{H5Aopen(f.id, name.c_str(), H5P_DEFAULT), H5Aclose};
  h5::Handle ft{attr.id >= 0 ? H5Aget_type(attr.id) : -1, H5Tclose};
  if (attr.id < 0 || ft.id < 0 || H5Tget_class(ft.id) != H5T_STRING)
    throw OutputError(path + ": attribute " + name + " is not a string");
  h5::Handle mt{H5Tcopy(H5T_C_S1), H5Tclose};
  if (H5Tis_variable_str(ft.id) > 0) {
    H5Tset_size(mt.id, H5T_VARIABLE);
    char* p = nullptr;
    if (H5Aread(attr.id, mt.id, &p) < 0) throw OutputError(path + ": cannot read attribute " + name);
    std::string s = p ? std::string(p) : std::string();
    H5free_memory(p);
    return s;
  }
  const std::size_t n = H5Tget_size(ft.id);
  H5Tset_size(mt.id, n);
  std::string s(n, '\0');
  if (H5Aread(attr.id, mt.id, s.data()) < 0) throw OutputError(path + ": cannot read attribute " + name);
  return std::string(s.c_str());
}

}  // namespace granflow
