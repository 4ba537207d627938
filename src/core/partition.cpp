// Cell partition (METIS or blocks) and extraction of one rank's local mesh from the global one.
#include "core/partition.hpp"

#include <algorithm>
#include <cstdlib>
#include <numeric>

#include "core/comm.hpp"
#include "core/error.hpp"

#ifdef GRANFLOW_HAVE_METIS
#include <metis.h>
#endif

namespace granflow {

bool metis_compiled() {
#ifdef GRANFLOW_HAVE_METIS
  return true;
#else
  return false;
#endif
}

PartitionMethod default_partition_method() { return metis_compiled() ? PartitionMethod::Metis : PartitionMethod::Block; }

std::string partition_method_name(PartitionMethod m) { return m == PartitionMethod::Metis ? "metis" : "block"; }

Index Decomposition::n_owned() const {
  Index n = 0;
  for (int r : cell_rank)
    if (r == rank) ++n;
  return n;
}

std::vector<int> partition_cells(const Mesh& global, int nparts, PartitionMethod method) {
  const Index nc = global.n_owned;
  if (nparts < 1) throw InputError("partition: need at least one part, got " + std::to_string(nparts));
  if (nparts > nc)
    throw InputError("partition: " + std::to_string(nparts) + " ranks for a mesh of " + std::to_string(nc) +
                     " cells; use at most one rank per cell");
  std::vector<int> part(static_cast<std::size_t>(nc), 0);
  if (nparts == 1) return part;
  if (method == PartitionMethod::Metis) {
#ifdef GRANFLOW_HAVE_METIS
    // Cell graph through interior faces (CSR), neighbours of each cell in ascending face order.
    auto fc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), global.face_cells);
    std::vector<idx_t> xadj(static_cast<std::size_t>(nc) + 1, 0);
    for (Index f = 0; f < global.n_interior_faces; ++f) {
      ++xadj[fc(f, 0) + 1];
      ++xadj[fc(f, 1) + 1];
    }
    for (Index c = 0; c < nc; ++c) xadj[c + 1] += xadj[c];
    std::vector<idx_t> adjncy(static_cast<std::size_t>(xadj[nc]));
    std::vector<idx_t> fill(xadj.begin(), xadj.end() - 1);
    for (Index f = 0; f < global.n_interior_faces; ++f) {
      adjncy[fill[fc(f, 0)]++] = fc(f, 1);
      adjncy[fill[fc(f, 1)]++] = fc(f, 0);
    }
    idx_t nvtxs = nc, ncon = 1, np = nparts, objval = 0;
    idx_t options[METIS_NOPTIONS];
    METIS_SetDefaultOptions(options);
    options[METIS_OPTION_SEED] = 20240607;  // fixed: the same partition on every run and rank
    options[METIS_OPTION_NUMBERING] = 0;
    std::vector<idx_t> mpart(static_cast<std::size_t>(nc), 0);
    const int rc = METIS_PartGraphKway(&nvtxs, &ncon, xadj.data(), adjncy.data(), nullptr, nullptr, nullptr, &np,
                                       nullptr, nullptr, options, &objval, mpart.data());
    if (rc != METIS_OK) throw Error("partition: METIS_PartGraphKway failed with status " + std::to_string(rc));
    for (Index c = 0; c < nc; ++c) part[c] = static_cast<int>(mpart[c]);
#else
    throw InputError("partition: this build has no METIS; use the block partition");
#endif
  } else {
    for (Index c = 0; c < nc; ++c)
      part[c] = static_cast<int>(static_cast<long long>(c) * nparts / nc);
  }
  std::vector<Index> count(static_cast<std::size_t>(nparts), 0);
  for (int p : part) ++count[p];
  for (int p = 0; p < nparts; ++p)
    if (count[p] == 0)
      throw InputError("partition: rank " + std::to_string(p) + " got no cells of the " + std::to_string(nc) +
                       "-cell mesh; use fewer ranks");
  return part;
}

PartitionMethod partition_method_from_env() {
  const char* e = std::getenv("GRANFLOW_PARTITION");
  if (!e || !*e) return default_partition_method();
  const std::string v = e;
  if (v == "block") return PartitionMethod::Block;
  if (v == "metis") {
    if (!metis_compiled()) throw InputError("GRANFLOW_PARTITION=metis, but this build has no METIS");
    return PartitionMethod::Metis;
  }
  throw InputError("GRANFLOW_PARTITION='" + v + "': expected 'metis' or 'block'");
}

Mesh distribute_mesh(const Mesh& global, const Comm& comm, Decomposition& dec) {
  std::vector<int> part;
  std::string err;
  if (comm.root()) {
    try {
      part = partition_cells(global, comm.size(), partition_method_from_env());
    } catch (const Error& e) {
      err = e.what();
      if (err.empty()) err = "partition failed";
    }
  }
  comm.bcast(err);
  if (!err.empty()) throw InputError(err);
  comm.bcast(part);
  return extract_local_mesh(global, part, comm.rank(), dec);
}

Decomposition serial_decomposition(const Mesh& mesh) {
  Decomposition d;
  d.n_global_cells = mesh.n_owned;
  d.n_global_faces = mesh.n_faces;
  d.cell_gid.resize(static_cast<std::size_t>(mesh.n_local));
  std::iota(d.cell_gid.begin(), d.cell_gid.end(), 0);
  d.face_gid.resize(static_cast<std::size_t>(mesh.n_faces));
  std::iota(d.face_gid.begin(), d.face_gid.end(), 0);
  d.cell_rank.assign(static_cast<std::size_t>(mesh.n_local), 0);
  return d;
}

Mesh extract_local_mesh(const Mesh& g, const std::vector<int>& part, int rank, Decomposition& dec) {
  const Index ngc = g.n_owned;
  if (static_cast<Index>(part.size()) != ngc) throw Error("extract_local_mesh: partition size differs from the mesh");
  auto h_cells = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.face_cells);
  auto h_area = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.face_area);
  auto h_normal = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.face_normal);
  auto h_fc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.face_centroid);
  auto h_region = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.cell_region);

  dec = Decomposition{};
  dec.rank = rank;
  dec.nranks = part.empty() ? 1 : *std::max_element(part.begin(), part.end()) + 1;
  dec.n_global_cells = ngc;
  dec.n_global_faces = g.n_faces;

  // Owned cells, then ghosts, each in ascending global id.
  std::vector<Index> local_of(static_cast<std::size_t>(ngc), -1);
  for (Index c = 0; c < ngc; ++c)
    if (part[c] == rank) {
      local_of[c] = static_cast<Index>(dec.cell_gid.size());
      dec.cell_gid.push_back(c);
    }
  const Index n_owned = static_cast<Index>(dec.cell_gid.size());
  std::vector<Index> ghosts;
  for (Index f = 0; f < g.n_faces; ++f) {
    const Index o = h_cells(f, 0), n = h_cells(f, 1);
    const bool mine_o = part[o] == rank, mine_n = n >= 0 && part[n] == rank;
    if (!mine_o && !mine_n) continue;
    dec.face_gid.push_back(f);
    if (n >= 0 && mine_o != mine_n) ghosts.push_back(mine_o ? n : o);
  }
  std::sort(ghosts.begin(), ghosts.end());
  ghosts.erase(std::unique(ghosts.begin(), ghosts.end()), ghosts.end());
  for (Index c : ghosts) {
    local_of[c] = static_cast<Index>(dec.cell_gid.size());
    dec.cell_gid.push_back(c);
  }
  const Index nl = static_cast<Index>(dec.cell_gid.size());
  const Index nf = static_cast<Index>(dec.face_gid.size());
  dec.cell_rank.resize(static_cast<std::size_t>(nl));
  for (Index c = 0; c < nl; ++c) dec.cell_rank[c] = part[dec.cell_gid[c]];

  Mesh m;
  m.origin = g.origin;
  m.dim = g.dim;
  m.n_owned = n_owned;
  m.n_local = nl;
  m.n_faces = nf;
  m.n_interior_faces = static_cast<Index>(
      std::lower_bound(dec.face_gid.begin(), dec.face_gid.end(), g.n_interior_faces) - dec.face_gid.begin());
  m.region_names = g.region_names;
  for (const Patch& gp : g.patches) {
    Patch p;
    p.name = gp.name;
    p.face_begin = static_cast<Index>(std::lower_bound(dec.face_gid.begin(), dec.face_gid.end(), gp.face_begin) -
                                      dec.face_gid.begin());
    p.face_end = static_cast<Index>(std::lower_bound(dec.face_gid.begin(), dec.face_gid.end(), gp.face_end) -
                                    dec.face_gid.begin());
    m.patches.push_back(p);
  }
  // Host connectivity of the local cells (node ids of the global point list, kept whole).
  m.points = g.points;
  m.cell_node_offsets.assign(1, 0);
  for (Index c = 0; c < nl; ++c) {
    const Index gc = dec.cell_gid[c];
    m.shapes.push_back(g.shapes[gc]);
    for (Index k = g.cell_node_offsets[gc]; k < g.cell_node_offsets[gc + 1]; ++k) m.cell_nodes.push_back(g.cell_nodes[k]);
    m.cell_node_offsets.push_back(static_cast<Index>(m.cell_nodes.size()));
  }

  // Geometry copied bit for bit; faces keep the global orientation. The CSR map built from it
  // lists each cell's faces in ascending local (= global) id: the order of the global map.
  HostGeometry hg(nf, nl);
  for (Index f = 0; f < nf; ++f) {
    const Index gf = dec.face_gid[f];
    hg.area(f) = h_area(gf);
    for (int d = 0; d < 3; ++d) {
      hg.normal(f, d) = h_normal(gf, d);
      hg.face_centroid(f, d) = h_fc(gf, d);
    }
    hg.face_cells(f, 0) = local_of[h_cells(gf, 0)];
    hg.face_cells(f, 1) = h_cells(gf, 1) >= 0 ? local_of[h_cells(gf, 1)] : -1;
  }
  for (Index c = 0; c < nl; ++c) {
    const Index gc = dec.cell_gid[c];
    hg.volume(c) = g.cell_volume_host(gc);
    for (int d = 0; d < 3; ++d) hg.cell_centroid(c, d) = g.cell_centroid_host(gc, d);
    hg.region(c) = h_region(gc);
  }
  hg.upload(m);

  const Real closure = max_cell_closure_error(m);
  if (closure > 1e-10)
    throw MeshError(g.origin + ": rank " + std::to_string(rank) + " has an owned cell that is not closed after " +
                    "the decomposition (relative |sum A n| = " + std::to_string(closure) + ")");
  return m;
}

}  // namespace granflow
