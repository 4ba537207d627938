// SPDX-License-Identifier: BSD-3-Clause
// Structured generators that feed the unstructured builder.
#include "core/generators.hpp"

#include <cmath>

#include "core/error.hpp"

namespace granflow {

MeshSource box_source(const BoxSpec& spec) {
  MeshSource s;
  s.origin = "<box generator>";
  std::array<std::vector<Real>, 3> x;
  int dim = 0;
  for (int d = 0; d < 3; ++d) {
    if (spec.n[d] < 1) throw MeshError("box generator: cells along axis " + std::to_string(d) + " must be >= 1");
    if (!(spec.hi[d] > spec.lo[d])) throw MeshError("box generator: extent along axis " + std::to_string(d) + " must be > 0");
    if (spec.n[d] > 1) ++dim;
    if (!spec.coords[d].empty()) {
      if (static_cast<Index>(spec.coords[d].size()) != spec.n[d] + 1)
        throw MeshError("box generator: coordinate list along axis " + std::to_string(d) + " needs n+1 entries");
      x[d] = spec.coords[d];
    } else {
      x[d].resize(spec.n[d] + 1);
      for (Index i = 0; i <= spec.n[d]; ++i)
        x[d][i] = spec.lo[d] + (spec.hi[d] - spec.lo[d]) * static_cast<Real>(i) / spec.n[d];
    }
  }
  s.dim = dim == 0 ? 1 : dim;
  const Index nx = spec.n[0], ny = spec.n[1], nz = spec.n[2];
  auto pid = [&](Index i, Index j, Index k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  s.points.reserve(static_cast<std::size_t>(nx + 1) * (ny + 1) * (nz + 1));
  for (Index k = 0; k <= nz; ++k)
    for (Index j = 0; j <= ny; ++j)
      for (Index i = 0; i <= nx; ++i) s.points.push_back({x[0][i], x[1][j], x[2][k]});
  s.shapes.reserve(static_cast<std::size_t>(nx) * ny * nz);
  s.cell_nodes.reserve(static_cast<std::size_t>(nx) * ny * nz * 8);
  s.cell_node_offsets.reserve(static_cast<std::size_t>(nx) * ny * nz + 1);
  for (Index k = 0; k < nz; ++k)
    for (Index j = 0; j < ny; ++j)
      for (Index i = 0; i < nx; ++i)
        s.add_cell(CellShape::Hex, {pid(i, j, k), pid(i + 1, j, k), pid(i + 1, j + 1, k), pid(i, j + 1, k),
                                    pid(i, j, k + 1), pid(i + 1, j, k + 1), pid(i + 1, j + 1, k + 1),
                                    pid(i, j + 1, k + 1)});
  s.patch_names = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};
  s.classify = [](const std::array<Real, 3>&, const std::array<Real, 3>& n) {
    for (int d = 0; d < 3; ++d) {
      if (n[d] < -0.5) return 2 * d;
      if (n[d] > 0.5) return 2 * d + 1;
    }
    return -1;
  };
  return s;
}

MeshSource line_source(const std::vector<Real>& x, Real area) {
  if (x.size() < 2) throw MeshError("line generator: needs at least 2 node coordinates (1 cell)");
  if (!(area > 0)) throw MeshError("line generator: cross-section area must be > 0");
  BoxSpec b;
  b.n = {static_cast<Index>(x.size()) - 1, 1, 1};
  const Real h = std::sqrt(area);
  b.lo = {x.front(), 0, 0};
  b.hi = {x.back(), h, h};
  b.coords[0] = x;
  MeshSource s = box_source(b);
  s.origin = "<line generator>";
  s.dim = 1;
  s.patch_names = {"xmin", "xmax", "sides"};
  s.classify = [](const std::array<Real, 3>&, const std::array<Real, 3>& nrm) {
    if (nrm[0] < -0.5) return 0;
    if (nrm[0] > 0.5) return 1;
    return 2;
  };
  return s;
}

MeshSource line_source(Index n, Real x0, Real x1, Real area) {
  if (n < 1) throw MeshError("line generator: cells must be >= 1");
  std::vector<Real> x(n + 1);
  for (Index i = 0; i <= n; ++i) x[i] = x0 + (x1 - x0) * static_cast<Real>(i) / n;
  return line_source(x, area);
}

}  // namespace granflow
