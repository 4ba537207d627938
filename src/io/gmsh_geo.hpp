// SPDX-License-Identifier: BSD-3-Clause
// Meshing a Gmsh .geo script with the gmsh command-line program at run time, into a private
// temporary folder that is removed again whatever happens. A .geo file is a program: unless the
// case trusts it (mesh.geo_trusted), scripts that run programs, read or write other files or set
// options outside Mesh/Geometry are refused before gmsh starts (check_geo_script), and gmsh always
// runs without a shell, in the temporary folder, under a time and a memory limit.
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
  bool trusted = false;                                   // skip check_geo_script (mesh.geo_trusted)
  double timeout_s = 30;                                  // gmsh's wall-clock limit
  double memory_mb = 8192;                                // gmsh's address-space limit
};

// The first construct of a .geo text that the untrusted policy refuses, as "line N: what", or ""
// when there is none. Refused: commands that run programs (SystemCall, NonBlockingSystemCall,
// OnelabRun), read other files (Include, Merge, MergeWithBoundingBox, ShapeFromFile), write files
// (Save, Print, Printf(...) > / >> "file", CreateDir, Plugin runs), stall (Sleep), and option
// assignments outside the Mesh and Geometry categories (General.* except a few display options,
// Print.*, Solver.*, PostProcessing.*, View.*), which could make gmsh save files on exit.
// Comments and string contents are not scanned; Gmsh keywords are case-sensitive.
std::string check_geo_script(const std::string& text);

// Runs `gmsh -3 -format msh41 -nt 1 GEO -o TMP/mesh.msh [-setnumber NAME VALUE]...` in a fresh
// folder under the system temporary directory (its working folder, HOME and TMPDIR), reads the
// .msh 4.1 file and removes the folder. Throws MeshError when the script is refused by the
// policy, gmsh cannot be found or started ("install the Debian package gmsh"), exits non-zero
// (with the last lines of its log), exceeds its time or memory limit, or writes no mesh; the
// reader's errors name the .geo file.
MeshSource mesh_geo_with_gmsh(const GeoMeshRequest& req);

}  // namespace granflow
