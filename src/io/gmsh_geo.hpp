// Meshing a Gmsh .geo script with the gmsh command-line program at run time, into a private
// temporary folder that is removed again whatever happens (nothing is written anywhere else).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/mesh.hpp"

namespace granflow {

struct GeoMeshRequest {
  std::string geo_path;                                   // existing .geo file
  std::vector<std::pair<std::string, double>> numbers;   // -setnumber NAME VALUE (DefineConstant overrides)
  std::string gmsh = "gmsh";                              // executable: a name looked up in PATH, or a path
};

// Runs `gmsh -3 -format msh41 -nt 1 GEO -o TMP/mesh.msh [-setnumber NAME VALUE]...` in a fresh
// folder under the system temporary directory, reads the .msh 4.1 file and removes the folder.
// Throws MeshError when gmsh cannot be found or started ("install the Debian package gmsh"),
// exits non-zero (with the last lines of its log) or writes no mesh; the reader's errors name
// the .geo file.
MeshSource mesh_geo_with_gmsh(const GeoMeshRequest& req);

// The executable gmsh would be started as (a path), or "" when `name` is not found.
std::string find_executable(const std::string& name);

}  // namespace granflow
