// SPDX-License-Identifier: BSD-3-Clause
// Cell partition (METIS or blocks) and extraction of one rank's local mesh from the global one.
#include "core/partition.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <numeric>

#include "core/byte_buffer.hpp"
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

namespace {

// METIS k-way on the graph of groups (vertex weight: cells, edge weight: shared faces) or blocks
// of consecutive groups; `what` names a group in the errors ("cells", "cell columns").
std::vector<int> partition_impl(const Mesh& global, const std::vector<Index>& group_of_cell, Index ng, int nparts,
                                PartitionMethod method, const std::string& what,
                                const std::vector<Index>& second_weight = {}) {
  const Index nc = global.n_owned;
  if (static_cast<Index>(group_of_cell.size()) != nc) throw Error("partition_groups: one group per cell is needed");
  if (nparts < 1) throw InputError("partition: need at least one part, got " + std::to_string(nparts));
  if (nparts > ng)
    throw InputError("partition: " + std::to_string(nparts) + " ranks for a mesh of " + std::to_string(ng) + " " +
                     what + "; use at most one rank per " + (what == "cells" ? "cell" : "column") +
                     (what == "cells" ? "" : " (each column stays on one rank)"));
  std::vector<Index> size(static_cast<std::size_t>(ng), 0);
  for (Index g : group_of_cell) {
    if (g < 0 || g >= ng) throw Error("partition_groups: group id out of range");
    ++size[g];
  }
  std::vector<int> gpart(static_cast<std::size_t>(ng), 0);
  if (nparts > 1 && method == PartitionMethod::Metis) {
#ifdef GRANFLOW_HAVE_METIS
    // Group graph: an edge per pair of groups sharing interior faces, weighted by their number.
    auto fc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), global.face_cells);
    std::vector<std::vector<std::pair<Index, idx_t>>> nb(static_cast<std::size_t>(ng));
    auto link = [&](Index a, Index b) {
      auto& l = nb[a];
      for (auto& e : l)
        if (e.first == b) {
          ++e.second;
          return;
        }
      l.emplace_back(b, 1);
    };
    for (Index f = 0; f < global.n_interior_faces; ++f) {
      const Index a = group_of_cell[fc(f, 0)], b = group_of_cell[fc(f, 1)];
      if (a == b) continue;
      link(a, b);
      link(b, a);
    }
    // A second balance constraint (METIS multi-constraint), when given: its own weight per group.
    idx_t ncon = 1;
    if (!second_weight.empty()) {
      if (static_cast<Index>(second_weight.size()) != ng) throw Error("partition_groups: one second weight per group");
      for (Index w : second_weight) ncon = w > 0 ? 2 : ncon;
    }
    std::vector<idx_t> xadj{0}, adjncy, adjwgt, vwgt;
    for (Index g = 0; g < ng; ++g) {
      vwgt.push_back(size[g]);
      if (ncon == 2) vwgt.push_back(second_weight[g]);
    }
    for (Index g = 0; g < ng; ++g) {
      for (const auto& e : nb[g]) {
        adjncy.push_back(static_cast<idx_t>(e.first));
        adjwgt.push_back(e.second);
      }
      xadj.push_back(static_cast<idx_t>(adjncy.size()));
    }
    idx_t nvtxs = ng, np = nparts, objval = 0;
    idx_t options[METIS_NOPTIONS];
    METIS_SetDefaultOptions(options);
    options[METIS_OPTION_SEED] = 20240607;
    options[METIS_OPTION_NUMBERING] = 0;
    // Imbalance at most 1 % (METIS' default is 3 %): every step ends in reductions, so the
    // largest part sets the pace, and 3 % more cells on one rank cost 3 % of the run.
    options[METIS_OPTION_UFACTOR] = 10;
    std::vector<idx_t> mpart(static_cast<std::size_t>(ng), 0);
    const int rc = METIS_PartGraphKway(&nvtxs, &ncon, xadj.data(), adjncy.data(), vwgt.data(), nullptr, adjwgt.data(),
                                       &np, nullptr, nullptr, options, &objval, mpart.data());
    if (rc != METIS_OK) throw Error("partition: METIS_PartGraphKway failed with status " + std::to_string(rc));
    for (Index g = 0; g < ng; ++g) gpart[g] = static_cast<int>(mpart[g]);
#else
    throw InputError("partition: this build has no METIS; use the block partition");
#endif
  } else if (nparts > 1) {
    // Blocks of consecutive groups holding ~nc / nparts cells each.
    long long seen = 0;
    for (Index g = 0; g < ng; ++g) {
      gpart[g] = static_cast<int>(std::min<long long>(nparts - 1, (2 * seen + size[g]) * nparts / (2LL * nc)));
      seen += size[g];
    }
  }
  std::vector<int> part(static_cast<std::size_t>(nc));
  for (Index c = 0; c < nc; ++c) part[c] = gpart[group_of_cell[c]];
  std::vector<Index> count(static_cast<std::size_t>(nparts), 0);
  for (int p : part) ++count[p];
  for (int p = 0; p < nparts; ++p)
    if (count[p] == 0 && !second_weight.empty())  // the second constraint could not be met: without it
      return partition_impl(global, group_of_cell, ng, nparts, method, what);
  for (int p = 0; p < nparts; ++p)
    if (count[p] == 0)
      throw InputError("partition: rank " + std::to_string(p) + " got no cells of the " + std::to_string(nc) +
                       "-cell mesh (" + std::to_string(ng) + " " + what + "); use fewer ranks");
  return part;
}

}  // namespace

std::vector<int> partition_cells(const Mesh& global, int nparts, PartitionMethod method) {
  std::vector<Index> self(static_cast<std::size_t>(global.n_owned));
  std::iota(self.begin(), self.end(), 0);
  return partition_impl(global, self, global.n_owned, nparts, method, "cells");
}

std::vector<int> partition_groups(const Mesh& global, const std::vector<Index>& group_of_cell, Index ng, int nparts,
                                  PartitionMethod method, const std::vector<Index>& second_weight) {
  return partition_impl(global, group_of_cell, ng, nparts, method, "cell columns", second_weight);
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

namespace {

// Host mirrors of the global mesh's device arrays that a cut reads (made once for all ranks).
struct GlobalHost {
  explicit GlobalHost(const Mesh& g)
      : cells(Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.face_cells)),
        area(Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.face_area)),
        normal(Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.face_normal)),
        fc(Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.face_centroid)),
        region(Kokkos::create_mirror_view_and_copy(HostMemSpace(), g.cell_region)) {}
  FaceCellsView::HostMirror cells;
  ScalarField::HostMirror area;
  VecField::HostMirror normal, fc;
  IndexView::HostMirror region;
};

// One rank's local mesh on the host: the Mesh's host members (device Views still empty), its
// geometry and its decomposition record.
struct LocalPiece {
  Mesh mesh;
  HostGeometry geom{0, 0};
  Decomposition dec;
};

LocalPiece cut_piece(const Mesh& g, const GlobalHost& gh, const std::vector<int>& part, int rank) {
  const Index ngc = g.n_owned;
  if (static_cast<Index>(part.size()) != ngc) throw Error("extract_local_mesh: partition size differs from the mesh");
  LocalPiece piece;
  Decomposition& dec = piece.dec;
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
    const Index o = gh.cells(f, 0), n = gh.cells(f, 1);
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

  Mesh& m = piece.mesh;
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
  // Host connectivity of the local cells, with the points they use (renumbered in first-use order).
  std::vector<Index> point_of(g.points.size(), -1);
  m.cell_node_offsets.assign(1, 0);
  for (Index c = 0; c < nl; ++c) {
    const Index gc = dec.cell_gid[c];
    m.shapes.push_back(g.shapes[gc]);
    for (Index k = g.cell_node_offsets[gc]; k < g.cell_node_offsets[gc + 1]; ++k) {
      const Index gp = g.cell_nodes[k];
      if (point_of[gp] < 0) {
        point_of[gp] = static_cast<Index>(m.points.size());
        m.points.push_back(g.points[gp]);
      }
      m.cell_nodes.push_back(point_of[gp]);
    }
    m.cell_node_offsets.push_back(static_cast<Index>(m.cell_nodes.size()));
  }

  // Geometry copied bit for bit; faces keep the global orientation. The CSR map built from it
  // lists each cell's faces in ascending local (= global) id: the order of the global map.
  HostGeometry& hg = piece.geom;
  hg = HostGeometry(nf, nl);
  for (Index f = 0; f < nf; ++f) {
    const Index gf = dec.face_gid[f];
    hg.area(f) = gh.area(gf);
    for (int d = 0; d < 3; ++d) {
      hg.normal(f, d) = gh.normal(gf, d);
      hg.face_centroid(f, d) = gh.fc(gf, d);
    }
    hg.face_cells(f, 0) = local_of[gh.cells(gf, 0)];
    hg.face_cells(f, 1) = gh.cells(gf, 1) >= 0 ? local_of[gh.cells(gf, 1)] : -1;
  }
  for (Index c = 0; c < nl; ++c) {
    const Index gc = dec.cell_gid[c];
    hg.volume(c) = g.cell_volume_host(gc);
    for (int d = 0; d < 3; ++d) hg.cell_centroid(c, d) = g.cell_centroid_host(gc, d);
    hg.region(c) = gh.region(gc);
  }
  return piece;
}

// Device Views of the piece, and the check that every owned cell is still closed.
Mesh assemble(LocalPiece&& piece, Decomposition& dec) {
  Mesh m = std::move(piece.mesh);
  piece.geom.upload(m);
  dec = std::move(piece.dec);
  const Real closure = max_cell_closure_error(m);
  if (closure > 1e-10)
    throw MeshError(m.origin + ": rank " + std::to_string(dec.rank) + " has an owned cell that is not closed after " +
                    "the decomposition (relative |sum A n| = " + std::to_string(closure) + ")");
  return m;
}

// ---- a piece as bytes (rank 0 -> its rank) ----------------------------------------------------

// Every member of a piece in one order, for packing (ByteWriter) and unpacking (ByteReader).
template <class Ar>
void visit_piece(Ar& ar, LocalPiece& pc) {
  Mesh& m = pc.mesh;
  ar.io(m.origin);
  ar.io(m.dim);
  ar.io(m.n_owned);
  ar.io(m.n_local);
  ar.io(m.n_faces);
  ar.io(m.n_interior_faces);
  auto np = static_cast<std::uint64_t>(m.patches.size());
  ar.io(np);
  if (Ar::reading) m.patches.assign(static_cast<std::size_t>(np), Patch{});
  for (Patch& p : m.patches) {
    ar.io(p.name);
    ar.io(p.face_begin);
    ar.io(p.face_end);
  }
  auto nr = static_cast<std::uint64_t>(m.region_names.size());
  ar.io(nr);
  if (Ar::reading) m.region_names.assign(static_cast<std::size_t>(nr), std::string());
  for (auto& r : m.region_names) ar.io(r);
  ar.io(m.points);
  ar.io(m.shapes);
  ar.io(m.cell_node_offsets);
  ar.io(m.cell_nodes);
  if (Ar::reading) pc.geom = HostGeometry(m.n_faces, m.n_local);
  ar.io_view(pc.geom.area);
  ar.io_view(pc.geom.normal);
  ar.io_view(pc.geom.face_centroid);
  ar.io_view(pc.geom.face_cells);
  ar.io_view(pc.geom.volume);
  ar.io_view(pc.geom.cell_centroid);
  ar.io_view(pc.geom.region);
  Decomposition& d = pc.dec;
  ar.io(d.rank);
  ar.io(d.nranks);
  ar.io(d.n_global_cells);
  ar.io(d.n_global_faces);
  ar.io(d.cell_gid);
  ar.io(d.face_gid);
  ar.io(d.cell_rank);
}

std::string pack_piece(const LocalPiece& pc) {
  ByteWriter w;
  visit_piece(w, const_cast<LocalPiece&>(pc));  // the writer only reads it
  return std::move(w.out);
}

LocalPiece unpack_piece(const std::string& bytes) {
  ByteReader r{bytes, "distribute_mesh: mesh piece"};
  LocalPiece pc;
  visit_piece(r, pc);
  if (!r.done()) throw Error("distribute_mesh: mesh piece has trailing bytes");
  return pc;
}

}  // namespace

Mesh extract_local_mesh(const Mesh& g, const std::vector<int>& part, int rank, Decomposition& dec) {
  return assemble(cut_piece(g, GlobalHost(g), part, rank), dec);
}

Mesh distribute_mesh(const Mesh* global, const Comm& comm, Decomposition& dec, const Partitioner& partitioner) {
  if (comm.root() && !global) throw Error("distribute_mesh: rank 0 needs the global mesh");
  std::vector<int> part;
  std::string err;
  if (comm.root()) {
    try {
      const PartitionMethod method = partition_method_from_env();
      part = partitioner ? partitioner(*global, comm.size(), method) : partition_cells(*global, comm.size(), method);
      if (static_cast<Index>(part.size()) != global->n_owned) throw Error("partition: one part per cell is needed");
    } catch (const Error& e) {
      err = e.what();
      if (err.empty()) err = "partition failed";
    }
  }
  comm.bcast(err);
  if (!err.empty()) throw InputError(err);
  if (!comm.root()) return assemble(unpack_piece(comm.recv(0)), dec);
  // Rank 0 cuts every piece and sends it as soon as it is cut (one piece in memory at a time).
  const GlobalHost gh(*global);
  for (int r = 1; r < comm.size(); ++r) comm.send(pack_piece(cut_piece(*global, gh, part, r)), r);
  return assemble(cut_piece(*global, gh, part, 0), dec);
}

void run_on_root(const Comm& comm, const std::function<void()>& work) {
  if (!comm.parallel()) {
    work();
    return;
  }
  // Rank 0's case and mesh errors are raised on every rank alike (kind 1: input, 2: mesh).
  int kind = 0;
  std::string what;
  if (comm.root()) {
    try {
      work();
    } catch (const InputError& e) {
      kind = 1;
      what = e.what();
    } catch (const MeshError& e) {
      kind = 2;
      what = e.what();
    } catch (const Error& e) {
      kind = 3;
      what = e.what();
    }
  }
  comm.bcast(kind);
  comm.bcast(what);
  if (kind == 1) throw InputError(what);
  if (kind == 2) throw MeshError(what);
  if (kind == 3) throw Error(what);
}

std::unique_ptr<Mesh> build_on_root(const Comm& comm, const std::function<Mesh()>& build) {
  std::unique_ptr<Mesh> m;
  run_on_root(comm, [&] { m = std::make_unique<Mesh>(build()); });
  return m;
}

}  // namespace granflow
