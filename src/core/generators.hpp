// SPDX-License-Identifier: BSD-3-Clause
// Mesh generators: 1D line, 2D/3D boxes (all as hexahedra; lower-dimensional meshes are one cell
// thick with "front"/"back" style patches), plus the bin geometries (wedge, full 3D cylinder).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/mesh.hpp"

namespace granflow {

struct BoxSpec {
  std::array<Index, 3> n{10, 10, 1};
  std::array<Real, 3> lo{0, 0, 0};
  std::array<Real, 3> hi{1, 1, 1};
  // Optional node coordinates per axis (size n+1), e.g. graded meshes; empty means uniform.
  std::array<std::vector<Real>, 3> coords;
};

// Patches: xmin, xmax, ymin, ymax, zmin, zmax. dim = number of axes with more than one cell.
MeshSource box_source(const BoxSpec& spec);

// 1D line [x0, x1] of n cells of cross-section area `area`. Patches: xmin, xmax, sides.
MeshSource line_source(Index n, Real x0, Real x1, Real area = 1.0);
// The same on given node coordinates x (increasing, >= 2 entries), e.g. a graded strip.
MeshSource line_source(const std::vector<Real>& x, Real area);

}  // namespace granflow
