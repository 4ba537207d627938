// SPDX-License-Identifier: BSD-3-Clause
// Reader for Gmsh .msh 4.1 ASCII meshes: first-order tets, hexes, prisms and pyramids as cells;
// triangles and quads on physical surfaces as named boundary patches; physical volumes as regions.
#pragma once

#include <string>

#include "core/mesh.hpp"

namespace granflow {

// Reads `path` into a MeshSource for build_mesh. Patches are the physical surfaces (dimension 2)
// in ascending tag order, named by $PhysicalNames ("patch_<tag>" if unnamed); a surface element
// in several physical groups goes to the first one its entity lists. Regions are the physical
// volumes likewise ("region_<tag>" if unnamed; cells of volumes without one go to "unassigned");
// with no physical volumes everything is the one region "bulk". Cells keep the file order of
// the 3D elements, so "cell k" in a later build_mesh error is the k-th 3D element in the file.
// Points and lines are skipped; nodes are kept even if no cell uses them.
//
// Any problem (unreadable or truncated file, binary or a version other than 4.1, missing or
// misplaced section, bad count, undefined or repeated node or element tag, NaN coordinates,
// unsupported or high-order element type, no 3D elements) throws MeshError "<file>:<line>: what".
// No other exception escapes, and no count is trusted before it is checked against the bytes
// left in the file, so garbage input costs at most memory in proportion to its size.
MeshSource read_gmsh(const std::string& path);

// The same, on text already in memory; `origin` names it in messages (the fuzz entry point).
MeshSource parse_gmsh(const std::string& text, const std::string& origin);

}  // namespace granflow
