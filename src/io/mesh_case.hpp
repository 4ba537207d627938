// The `mesh:` section of a case: which generator or file, its parameters, and an estimate of
// the cell count made before anything is allocated (so a huge request is refused up front).
#pragma once

#include "core/mesh.hpp"
#include "io/case.hpp"

namespace granflow {

struct MeshRequest {
  MeshSource source;
  bool renumber = true;  // reverse Cuthill–McKee for locality
};

// Reads and validates the section, checks the estimated memory against `bytes_per_cell` x cells
// and the machine's memory, and builds the source (generators) or reads the file (gmsh).
MeshRequest read_mesh_request(const CaseNode& mesh, std::size_t bytes_per_cell);
Mesh build_mesh_from_case(const CaseNode& mesh, std::size_t bytes_per_cell);

// Physical memory of this machine in bytes (0 if unknown).
std::size_t physical_memory_bytes();

}  // namespace granflow
