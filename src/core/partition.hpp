// SPDX-License-Identifier: BSD-3-Clause
// Domain decomposition of a built (global) mesh: a cell partition (METIS k-way on the cell graph
// through interior faces, or contiguous blocks of the global numbering) and the local mesh of one
// rank: its owned cells, one layer of ghost cells (face neighbours of owned cells owned elsewhere),
// and the faces that touch an owned cell.
//
// Numbering that makes every owned cell's update bitwise equal to the 1-rank run:
//  - owned cells [0, n_owned) in ascending global id, ghosts [n_owned, n_local) in ascending
//    global id;
//  - local faces in ascending global face id, so interior faces stay first and each boundary
//    patch stays one contiguous range, and every cell's CSR face list is in ascending global face
//    id: the order of the 1-rank CSR map, hence the same summation order in every gather;
//  - every face keeps its global orientation (owner, neighbour, normal) and all geometry is copied
//    bit for bit from the global mesh, so face arithmetic is identical on every rank.
// Ghost cells carry only the faces they share with owned cells: kernels over cells run on
// [0, n_owned) and ghost values come from the halo exchange, never from a ghost's own gather.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/mesh.hpp"

namespace granflow {

enum class PartitionMethod { Metis, Block };

// "metis" or "block"; METIS when compiled in, otherwise block.
PartitionMethod default_partition_method();
bool metis_compiled();
std::string partition_method_name(PartitionMethod m);

// part[c] in [0, nparts) for every global cell c; deterministic (METIS with a fixed seed).
// Throws InputError when nparts exceeds the cell count or a part comes out empty.
std::vector<int> partition_cells(const Mesh& global, int nparts, PartitionMethod method);

// A cell partition that keeps groups of cells whole (e.g. the vertical cell columns of a bin,
// whose column sums must stay on one rank): group_of_cell[c] in [0, n_groups) for every global
// cell. METIS k-way on the group graph (vertex weight: cells in the group; edge weight: faces
// between two groups), or contiguous blocks of groups in group order balanced by cell count.
// Same errors as partition_cells, counted in cell columns. `second_weight` (per group, optional):
// METIS balances it too, as a second constraint (multi-constraint k-way), for work that only
// some groups have; the block partition ignores it.
std::vector<int> partition_groups(const Mesh& global, const std::vector<Index>& group_of_cell, Index n_groups,
                                  int nparts, PartitionMethod method, const std::vector<Index>& second_weight = {});

struct Decomposition {
  int rank = 0;
  int nranks = 1;
  Index n_global_cells = 0;
  Index n_global_faces = 0;
  std::vector<Index> cell_gid;   // per local cell (owned, then ghosts)
  std::vector<Index> face_gid;   // per local face
  std::vector<int> cell_rank;    // per local cell: the rank that owns it
  Index n_owned() const;
};

// The local mesh of `rank` under `part` (the same part vector on every rank), and its
// decomposition record. The global mesh is only read.
Mesh extract_local_mesh(const Mesh& global, const std::vector<int>& part, int rank, Decomposition& dec);

class Comm;

// Collective: rank 0 partitions the global mesh (`global`, needed on rank 0 only; other ranks
// pass nullptr and never hold it) and a partition error reaches every rank as the same
// InputError; rank 0 then cuts each rank's local mesh and sends it (host arrays only, one piece
// at a time) and every rank uploads its own piece. Method: `GRANFLOW_PARTITION=block|metis` in
// the environment, else the default.
// `partitioner` (rank 0 only), when given, replaces partition_cells: it returns the part of
// every global cell for comm.size() parts.
using Partitioner = std::function<std::vector<int>(const Mesh& global, int nparts, PartitionMethod method)>;
Mesh distribute_mesh(const Mesh* global, const Comm& comm, Decomposition& dec, const Partitioner& partitioner = {});
// Runs `work` on rank 0 only (on every rank of a 1-rank run); an InputError or MeshError it
// throws is raised on every rank alike, so no rank waits for a rank that stopped.
void run_on_root(const Comm& comm, const std::function<void()>& work);
// run_on_root for a mesh build. Returns nullptr on the other ranks.
std::unique_ptr<Mesh> build_on_root(const Comm& comm, const std::function<Mesh()>& build);
PartitionMethod partition_method_from_env();

// The identity decomposition of a 1-rank run (global ids = local ids).
Decomposition serial_decomposition(const Mesh& mesh);

}  // namespace granflow
