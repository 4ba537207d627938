// SPDX-License-Identifier: BSD-3-Clause
// Mesh sources for the flat-bottomed cylindrical bin with a central orifice (src/README.md): the
// axisymmetric wedge (hexes, prisms on the axis) and the full 3D O-grid (all hexes).
#pragma once

#include <vector>

#include "core/mesh.hpp"

namespace granflow {

// The axisymmetric wedge: (r, z) cells extruded over +-wedge_angle/2 about the x axis. A node at
// (r, z) becomes (r cos(a/2), -r sin(a/2), z) on the front side and (r cos(a/2), +r sin(a/2), z)
// on the back side; the cells touching the axis are prisms, the others hexes.
//
// Every face is planar (the outer faces are straight chords of the arc), so each cell is an exact
// polyhedron and build_mesh's volumes are exact up to round-off:
//   total volume  = H R^2 sin(a) / 2      (the true sector is H R^2 a / 2;
//                                          relative deficit 1 - sin(a)/a ~ a^2/6 = 1.27e-3 at 5 deg)
//   orifice area  = r_o^2 sin(a) / 2,  bottom = (R^2 - r_o^2) sin(a) / 2,  top = R^2 sin(a) / 2
//   wall area     = 2 H R sin(a/2),    wedge_front = wedge_back = H R
// An axisymmetric solver divides by the wedge angle, so the polygonal factor sin(a)/a cancels in
// anything per radian; it does not cancel when comparing absolute volumes with the real bin.
//
// Patches (in this order): wall (r = R), bottom (z = 0, r > r_o), orifice (z = 0, r < r_o),
// top (z = H), wedge_front (the -y side), wedge_back (the +y side). dim = 2.
struct WedgeBinSpec {
  Real diameter = 0.55;          // m
  Real height = 0.77;            // m
  Real orifice_diameter = 0.075; // m
  Real wedge_angle_deg = 5.0;    // (0, 90]
  Index nr = 44;                 // radial cells, axis to wall
  Index nz = 120;                // vertical cells
  // Radial cells inside the orifice (0: in proportion to r_o / R, at least 1). A node ring sits
  // exactly at r_o, so the orifice patch is exact.
  Index nr_orifice = 0;
  // Ratio of the last to the first cell size (geometric), 1 = uniform. Radial grading applies to
  // [r_o, R] (> 1 coarsens towards the wall); the orifice part stays uniform. Vertical grading
  // applies bottom to top.
  Real radial_grading = 1.0;
  Real vertical_grading = 1.0;
};

MeshSource wedge_bin_source(const WedgeBinSpec& spec);

// The full 3D bin as an O-grid with no degenerate axis: a core block (n_core x n_core hexes)
// whose boundary is a square bulged towards a circle, then rings of hexes along radial lines out
// to the wall. The N = 4 n_core ring nodes on each circle are equally spaced in angle, and one
// node circle sits exactly at r_o: the orifice patch is the bottom of the core block plus the
// inner ring, i.e. the regular N-gon inscribed in the orifice circle.
//
// Every face is planar (vertical quads, horizontal quads), so the volumes are exact polyhedra:
//   total volume  = H (N/2) R^2 sin(2 pi/N)       orifice area = (N/2) r_o^2 sin(2 pi/N)
//   wall area     = H N 2 R sin(pi/N)             top = (N/2) R^2 sin(2 pi/N), bottom = top - orifice
// The relative deficit against the true circle/cylinder is 1 - sin(t)/t with t = 2 pi/N, bounded
// by t^2/6: 1.6e-3 for the default n_core = 16 (N = 64), 4.1e-4 for n_core = 32. The wall area
// deficit is 1 - sin(t/2)/(t/2) <= t^2/24.
//
// Patches (in this order): wall, bottom, orifice, top. dim = 3.
struct CylinderBinSpec {
  Real diameter = 0.55;          // m
  Real height = 0.77;            // m
  Real orifice_diameter = 0.075; // m
  Index n_core = 16;             // cells across the core block (and tangential cells per quarter)
  Index n_ring = 32;             // radial cells from the orifice circle to the wall
  Index nz = 64;                 // vertical cells
  // Radial cells between the core block and the orifice circle (0: chosen so that those cells
  // are about as long radially as they are wide at r_o).
  Index n_inner = 0;
  // Core half-size as a fraction of r_o (the square's corners must stay well inside r_o).
  Real core_fraction = 0.5;
  // How far the core block's sides bulge from the square (0) towards the circle through its
  // corners (1). It opens the three cells meeting at a core corner from 90/135/135 degrees
  // towards 120 each: at the defaults, min scaled Jacobian 0.707 -> 0.858 and max
  // non-orthogonality 34 -> 24 degrees for bulge 0 -> 0.4 (worse again beyond ~0.42).
  Real core_bulge = 0.4;
  // Geometric size ratio last/first cell: radial over [r_o, R], vertical bottom to top.
  Real radial_grading = 1.0;
  Real vertical_grading = 1.0;
};

MeshSource cylinder_bin_source(const CylinderBinSpec& spec);

// Node coordinates x0 = c[0] < ... < c[n] = x1 with a geometric size ratio last/first = ratio.
std::vector<Real> graded_coordinates(Real x0, Real x1, Index n, Real ratio);

// Smallest scaled Jacobian over the corners of the hexahedra of a source (1 for a rectangular
// box, <= 0 for an inverted or degenerate corner); other shapes are skipped. Returns 1 if there
// are no hexahedra.
Real min_hex_scaled_jacobian(const MeshSource& src);

}  // namespace granflow
