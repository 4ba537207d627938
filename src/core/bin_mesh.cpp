// SPDX-License-Identifier: BSD-3-Clause
// The bin generators: the axisymmetric wedge and the 3D O-grid cylinder, both with a node ring at
// the orifice radius, fed to the unstructured builder through a boundary classifier.
#include "core/bin_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/constants.hpp"
#include "core/error.hpp"

namespace granflow {

namespace {


void require(bool ok, const char* gen, const std::string& what) {
  if (!ok) throw MeshError(std::string(gen) + ": " + what);
}

bool positive_finite(Real x) { return std::isfinite(x) && x > 0; }

}  // namespace

std::vector<Real> graded_coordinates(Real x0, Real x1, Index n, Real ratio) {
  if (n < 1) throw MeshError("graded_coordinates: need at least one cell");
  if (!positive_finite(ratio)) throw MeshError("graded_coordinates: grading ratio must be > 0");
  std::vector<Real> c(static_cast<std::size_t>(n) + 1);
  // Sizes h_k = q^k with q^(n-1) = ratio, normalised to the interval length.
  const Real q = n > 1 ? std::pow(ratio, 1.0 / (n - 1)) : 1.0;
  std::vector<Real> partial(static_cast<std::size_t>(n) + 1, 0.0);
  Real h = 1.0;
  for (Index k = 0; k < n; ++k) {
    partial[k + 1] = partial[k] + h;
    h *= q;
  }
  for (Index k = 0; k <= n; ++k) c[k] = x0 + (x1 - x0) * (partial[k] / partial[n]);
  c[0] = x0;
  c[n] = x1;  // exact ends, so rings and walls sit exactly where the patches say
  return c;
}

MeshSource wedge_bin_source(const WedgeBinSpec& spec) {
  const char* gen = "wedge bin generator";
  require(positive_finite(spec.diameter), gen, "diameter must be > 0");
  require(positive_finite(spec.height), gen, "height must be > 0");
  require(positive_finite(spec.orifice_diameter) && spec.orifice_diameter < spec.diameter, gen,
          "orifice_diameter must be in (0, diameter)");
  require(std::isfinite(spec.wedge_angle_deg) && spec.wedge_angle_deg > 0 && spec.wedge_angle_deg <= 90, gen,
          "wedge_angle_deg must be in (0, 90]");
  require(spec.nr >= 2, gen, "nr must be >= 2 (one cell inside the orifice, one outside)");
  require(spec.nz >= 1, gen, "nz must be >= 1");
  require(spec.nr_orifice >= 0 && spec.nr_orifice < spec.nr, gen, "nr_orifice must be in [0, nr)");
  require(positive_finite(spec.radial_grading) && positive_finite(spec.vertical_grading), gen,
          "grading ratios must be > 0");

  const Real R = 0.5 * spec.diameter, ro = 0.5 * spec.orifice_diameter, H = spec.height;
  const Index nr = spec.nr, nz = spec.nz;
  const Index no = spec.nr_orifice > 0
                       ? spec.nr_orifice
                       : std::max<Index>(1, std::min<Index>(nr - 1, static_cast<Index>(std::lround(nr * ro / R))));
  std::vector<Real> r = graded_coordinates(0.0, ro, no, 1.0);
  const std::vector<Real> r_out = graded_coordinates(ro, R, nr - no, spec.radial_grading);
  r.insert(r.end(), r_out.begin() + 1, r_out.end());
  const std::vector<Real> z = graded_coordinates(0.0, H, nz, spec.vertical_grading);

  const Real half = 0.5 * spec.wedge_angle_deg * kPi / 180.0;
  const Real ch = std::cos(half), sh = std::sin(half);

  MeshSource s;
  s.origin = "<wedge bin generator>";
  s.dim = 2;
  // Node ids: the axis nodes first (one per z level), then front/back pairs per (r_i, z_k).
  auto axis = [&](Index k) { return k; };
  auto front = [&](Index i, Index k) { return (nz + 1) + 2 * ((i - 1) * (nz + 1) + k); };
  auto back = [&](Index i, Index k) { return front(i, k) + 1; };
  s.points.reserve(static_cast<std::size_t>(nz + 1) * (2 * nr + 1));
  for (Index k = 0; k <= nz; ++k) s.points.push_back({0.0, 0.0, z[k]});
  for (Index i = 1; i <= nr; ++i)
    for (Index k = 0; k <= nz; ++k) {
      s.points.push_back({r[i] * ch, -r[i] * sh, z[k]});
      s.points.push_back({r[i] * ch, r[i] * sh, z[k]});
    }
  const std::size_t ncell = static_cast<std::size_t>(nr) * nz;
  s.shapes.reserve(ncell);
  s.cell_nodes.reserve(ncell * 8);
  s.cell_node_offsets.reserve(ncell + 1);
  for (Index k = 0; k < nz; ++k) {
    // The axis cell is a prism: a hex there would have a zero-area face on the axis.
    s.add_cell(CellShape::Prism,
               {axis(k), front(1, k), back(1, k), axis(k + 1), front(1, k + 1), back(1, k + 1)});
    for (Index i = 1; i < nr; ++i)
      s.add_cell(CellShape::Hex, {front(i, k), front(i + 1, k), back(i + 1, k), back(i, k), front(i, k + 1),
                                  front(i + 1, k + 1), back(i + 1, k + 1), back(i, k + 1)});
  }

  s.patch_names = {"wall", "bottom", "orifice", "top", "wedge_front", "wedge_back"};
  // Bottom faces lie between the chords x = r_i cos(a/2), so the orifice ring's chord separates
  // them exactly; the side faces are told apart by their (known) outward normals.
  const Real x_orifice = ro * ch;
  s.classify = [=](const std::array<Real, 3>& c, const std::array<Real, 3>& n) {
    if (n[2] < -0.5) return c[0] < x_orifice ? 2 : 1;
    if (n[2] > 0.5) return 3;
    const Real d_wall = n[0];
    const Real d_front = -sh * n[0] - ch * n[1];
    const Real d_back = -sh * n[0] + ch * n[1];
    if (d_wall >= d_front && d_wall >= d_back) return 0;
    return d_front >= d_back ? 4 : 5;
  };
  return s;
}

MeshSource cylinder_bin_source(const CylinderBinSpec& spec) {
  const char* gen = "cylinder bin generator";
  require(positive_finite(spec.diameter), gen, "diameter must be > 0");
  require(positive_finite(spec.height), gen, "height must be > 0");
  require(positive_finite(spec.orifice_diameter) && spec.orifice_diameter < spec.diameter, gen,
          "orifice_diameter must be in (0, diameter)");
  require(spec.n_core >= 2, gen, "n_core must be >= 2");
  require(spec.n_ring >= 1, gen, "n_ring must be >= 1");
  require(spec.nz >= 1, gen, "nz must be >= 1");
  require(spec.n_inner >= 0, gen, "n_inner must be >= 0 (0 = automatic)");
  // Corners of the core at sqrt(2) a must stay inside r_o with room for the inner ring; 0.9 also
  // keeps every core cell inside the inscribed orifice polygon (cos(pi/8) > 0.9), which the
  // orifice classification relies on.
  require(std::isfinite(spec.core_fraction) && spec.core_fraction > 0 && spec.core_fraction * std::sqrt(2.0) <= 0.9,
          gen, "core_fraction must be in (0, 0.9/sqrt(2)]");
  require(std::isfinite(spec.core_bulge) && spec.core_bulge >= 0 && spec.core_bulge <= 0.8, gen,
          "core_bulge must be in [0, 0.8]");
  require(positive_finite(spec.radial_grading) && positive_finite(spec.vertical_grading), gen,
          "grading ratios must be > 0");

  const Real R = 0.5 * spec.diameter, ro = 0.5 * spec.orifice_diameter, H = spec.height;
  const Index n = spec.n_core, N = 4 * n, nz = spec.nz;
  const Real a = spec.core_fraction * ro, beta = spec.core_bulge;
  const Real dtheta = 2.0 * kPi / N;

  // Core boundary along the ray at angle index g: the square (radius a / max|cos|,|sin|) blended
  // with the circle through its corners. Every node outside the core lies on one of these rays.
  auto theta = [&](Index g) { return -0.25 * kPi + g * dtheta; };
  auto core_radius = [&](Index g) {
    const Real t = theta(g);
    const Real sq = a / std::max(std::fabs(std::cos(t)), std::fabs(std::sin(t)));
    return (1.0 - beta) * sq + beta * a * std::sqrt(2.0);
  };
  Index n_inner = spec.n_inner;
  if (n_inner == 0) {
    const Real t_mid = ro - ((1.0 - beta) * a + beta * a * std::sqrt(2.0));  // mid-side, theta = 0
    const Real t_corner = ro - a * std::sqrt(2.0);
    const Real width = ro * dtheta;
    n_inner = std::max<Index>(1, static_cast<Index>(std::lround(0.5 * (t_mid + t_corner) / width)));
  }
  const Index M = n_inner + spec.n_ring;  // node circles outside the core boundary

  // Radius of ring node (g, m), m = 0 on the core boundary, m = n_inner on r_o, m = M on R.
  const std::vector<Real> r_out = graded_coordinates(ro, R, spec.n_ring, spec.radial_grading);
  auto ring_radius = [&](Index g, Index m) {
    if (m <= n_inner) {
      const Real rc = core_radius(g);
      return m == n_inner ? ro : rc + (ro - rc) * static_cast<Real>(m) / n_inner;
    }
    return r_out[m - n_inner];
  };

  // 2D nodes: the core grid (i, j) first, then the rings m = 1..M, N nodes each.
  const Index n_core_nodes = (n + 1) * (n + 1);
  const Index n2 = n_core_nodes + M * N;
  auto core_id = [&](Index i, Index j) { return i + (n + 1) * j; };
  auto boundary_core_id = [&](Index g) {
    g = ((g % N) + N) % N;
    if (g < n) return core_id(n, g);
    if (g < 2 * n) return core_id(2 * n - g, n);
    if (g < 3 * n) return core_id(0, 3 * n - g);
    return core_id(g - 3 * n, 0);
  };
  auto ring_id = [&](Index g, Index m) {
    g = ((g % N) + N) % N;
    return m == 0 ? boundary_core_id(g) : n_core_nodes + (m - 1) * N + g;
  };

  std::vector<std::array<Real, 2>> p2(n2);
  auto boundary_point = [&](Index g) {
    const Real t = theta(g), rc = core_radius(g);
    return std::array<Real, 2>{rc * std::cos(t), rc * std::sin(t)};
  };
  // Core interior: a Coons patch of the four bulged sides, blended with the square's own node
  // spacing (u = (1 + tan t)/2), which reproduces the plain tensor grid when the bulge is 0.
  std::vector<Real> w(n + 1);
  for (Index i = 0; i <= n; ++i) w[i] = 0.5 * (1.0 + std::tan(-0.25 * kPi + i * 0.5 * kPi / n));
  w[0] = 0.0;
  w[n] = 1.0;
  const auto c00 = boundary_point(3 * n), c10 = boundary_point(0), c11 = boundary_point(n),
             c01 = boundary_point(2 * n);
  for (Index j = 0; j <= n; ++j)
    for (Index i = 0; i <= n; ++i) {
      const Real u = w[i], v = w[j];
      const auto bot = boundary_point(3 * n + i), top = boundary_point(2 * n - i);
      const auto left = boundary_point(3 * n - j), right = boundary_point(j);
      for (int d = 0; d < 2; ++d)
        p2[core_id(i, j)][d] = (1 - u) * left[d] + u * right[d] + (1 - v) * bot[d] + v * top[d] -
                               ((1 - u) * (1 - v) * c00[d] + u * (1 - v) * c10[d] + (1 - u) * v * c01[d] +
                                u * v * c11[d]);
    }
  for (Index m = 1; m <= M; ++m)
    for (Index g = 0; g < N; ++g) {
      const Real t = theta(g), rr = ring_radius(g, m);
      p2[ring_id(g, m)] = {rr * std::cos(t), rr * std::sin(t)};
    }

  // 2D quads, counter-clockwise seen from +z (so the bottom layer of each hex is Gmsh-ordered).
  std::vector<std::array<Index, 4>> q2;
  q2.reserve(static_cast<std::size_t>(n) * n + static_cast<std::size_t>(M) * N);
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) q2.push_back({core_id(i, j), core_id(i + 1, j), core_id(i + 1, j + 1), core_id(i, j + 1)});
  for (Index m = 0; m < M; ++m)
    for (Index g = 0; g < N; ++g) q2.push_back({ring_id(g, m), ring_id(g, m + 1), ring_id(g + 1, m + 1), ring_id(g + 1, m)});

  const std::vector<Real> z = graded_coordinates(0.0, H, nz, spec.vertical_grading);
  MeshSource s;
  s.origin = "<cylinder bin generator>";
  s.dim = 3;
  s.points.reserve(static_cast<std::size_t>(n2) * (nz + 1));
  for (Index k = 0; k <= nz; ++k)
    for (Index p = 0; p < n2; ++p) s.points.push_back({p2[p][0], p2[p][1], z[k]});
  const std::size_t ncell = q2.size() * static_cast<std::size_t>(nz);
  s.shapes.reserve(ncell);
  s.cell_nodes.reserve(ncell * 8);
  s.cell_node_offsets.reserve(ncell + 1);
  for (Index k = 0; k < nz; ++k) {
    const Index lo = n2 * k, hi = n2 * (k + 1);
    for (const auto& q : q2)
      s.add_cell(CellShape::Hex, {q[0] + lo, q[1] + lo, q[2] + lo, q[3] + lo, q[0] + hi, q[1] + hi, q[2] + hi, q[3] + hi});
  }

  s.patch_names = {"wall", "bottom", "orifice", "top"};
  // A bottom face is in the orifice when it lies inside the inscribed N-gon at r_o. Ring cells sit
  // between two rays, so the chord of their own sector decides; core cells are far inside it.
  const Real chord = ro * std::cos(0.5 * dtheta);
  s.classify = [=](const std::array<Real, 3>& c, const std::array<Real, 3>& nrm) {
    if (nrm[2] > 0.5) return 3;
    if (nrm[2] >= -0.5) return 0;
    Real phi = std::atan2(c[1], c[0]) + 0.25 * kPi;
    if (phi < 0) phi += 2.0 * kPi;
    const Index sector = std::min<Index>(N - 1, static_cast<Index>(phi / dtheta));
    const Real mid = -0.25 * kPi + (sector + 0.5) * dtheta;
    return c[0] * std::cos(mid) + c[1] * std::sin(mid) < chord ? 2 : 1;
  };
  return s;
}

Real min_hex_scaled_jacobian(const MeshSource& src) {
  // Corner k of a Gmsh hex and its three edge neighbours, in right-handed order.
  static const int nb[8][3] = {{1, 3, 4}, {2, 0, 5}, {3, 1, 6}, {0, 2, 7},
                               {7, 5, 0}, {4, 6, 1}, {5, 7, 2}, {6, 4, 3}};
  Real worst = 1.0;
  for (Index c = 0; c < src.n_cells(); ++c) {
    if (src.shapes[c] != CellShape::Hex) continue;
    const Index* cn = &src.cell_nodes[src.cell_node_offsets[c]];
    for (int k = 0; k < 8; ++k) {
      const auto& p = src.points[cn[k]];
      std::array<std::array<Real, 3>, 3> e;
      for (int l = 0; l < 3; ++l) {
        const auto& q = src.points[cn[nb[k][l]]];
        Real len = 0;
        for (int d = 0; d < 3; ++d) {
          e[l][d] = q[d] - p[d];
          len += e[l][d] * e[l][d];
        }
        len = std::sqrt(len);
        for (int d = 0; d < 3; ++d) e[l][d] = len > 0 ? e[l][d] / len : 0.0;
      }
      const Real det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                       e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                       e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
      worst = std::min(worst, det);
    }
  }
  return worst;
}

}  // namespace granflow
