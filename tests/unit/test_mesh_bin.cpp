// SPDX-License-Identifier: BSD-3-Clause
// The bin generators (axisymmetric wedge, 3D O-grid cylinder) through the unstructured builder:
// closure, exact polygonal volumes and patch areas, the polygonal bound against the true bin,
// CSR consistency and cell quality.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iostream>

#include "core/constants.hpp"
#include "core/bin_mesh.hpp"
#include "core/error.hpp"
#include "core/mesh.hpp"

using namespace granflow;

namespace {


void check_csr_consistent(const Mesh& m) {
  auto off = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_face_offsets);
  auto cf = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_faces);
  auto sg = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_face_sign);
  auto fc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_cells);
  ASSERT_EQ(off(0), 0);
  std::vector<int> seen(m.n_faces, 0);
  for (Index c = 0; c < m.n_local; ++c) {
    ASSERT_LE(off(c), off(c + 1));
    for (Index k = off(c); k < off(c + 1); ++k) {
      const Index f = cf(k);
      ASSERT_TRUE(f >= 0 && f < m.n_faces);
      ASSERT_TRUE(fc(f, 0) == c || fc(f, 1) == c) << "cell " << c << " lists face " << f << " it does not touch";
      ASSERT_EQ(sg(k), fc(f, 0) == c ? 1.0 : -1.0);
      ++seen[f];
    }
  }
  for (Index f = 0; f < m.n_faces; ++f) {
    ASSERT_EQ(seen[f], f < m.n_interior_faces ? 2 : 1) << "face " << f;
    ASSERT_EQ(fc(f, 1) >= 0, f < m.n_interior_faces) << "face " << f;
  }
}

Real patch_area(const Mesh& m, const std::string& name) {
  auto a = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_area);
  const Patch& p = m.patch(name);
  Real s = 0;
  for (Index f = p.face_begin; f < p.face_end; ++f) s += a(f);
  return s;
}

Real min_volume(const Mesh& m) {
  Real v = m.cell_volume_host(0);
  for (Index c = 0; c < m.n_owned; ++c) v = std::min(v, m.cell_volume_host(c));
  return v;
}

// Largest angle (degrees) between an interior face normal and the owner -> neighbour centroid line.
Real max_non_orthogonality_deg(const Mesh& m) {
  auto n = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_normal);
  auto fc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_cells);
  Real worst = 0;
  for (Index f = 0; f < m.n_interior_faces; ++f) {
    Real d[3], len = 0, dn = 0;
    for (int k = 0; k < 3; ++k) {
      d[k] = m.cell_centroid_host(fc(f, 1), k) - m.cell_centroid_host(fc(f, 0), k);
      len += d[k] * d[k];
      dn += d[k] * n(f, k);
    }
    worst = std::max(worst, std::acos(std::min(1.0, dn / std::sqrt(len))) * 180.0 / kPi);
  }
  return worst;
}

void expect_rel(Real got, Real want, Real tol, const char* what) {
  EXPECT_LE(std::fabs(got - want), tol * std::fabs(want)) << what << ": got " << got << ", want " << want;
}

}  // namespace

TEST(MeshBin, PaperWedgeIsClosedAndExactPolygonally) {
  const WedgeBinSpec spec;  // the paper's bin at the default resolution
  const Mesh m = build_mesh(wedge_bin_source(spec));
  const Real R = 0.275, ro = 0.0375, H = 0.77, alpha = 5.0 * kPi / 180.0;
  EXPECT_EQ(m.dim, 2);
  EXPECT_EQ(m.n_owned, spec.nr * spec.nz);
  EXPECT_LT(max_cell_closure_error(m), 1e-12);
  EXPECT_GT(min_volume(m), 0.0);
  EXPECT_EQ(m.find_patch("unassigned"), nullptr) << "every boundary face belongs to a named patch";

  const Real v_poly = H * R * R * std::sin(alpha) / 2;
  const Real v_true = H * R * R * alpha / 2;
  expect_rel(m.total_volume(), v_poly, 1e-12, "volume vs straight-chord polygon");
  const Real deficit = 1.0 - m.total_volume() / v_true;
  EXPECT_GT(deficit, 0.0);
  EXPECT_LT(deficit, alpha * alpha / 6.0) << "chord deficit is bounded by alpha^2/6";

  expect_rel(patch_area(m, "orifice"), ro * ro * std::sin(alpha) / 2, 1e-12, "orifice area");
  expect_rel(patch_area(m, "bottom"), (R * R - ro * ro) * std::sin(alpha) / 2, 1e-12, "bottom area");
  expect_rel(patch_area(m, "top"), R * R * std::sin(alpha) / 2, 1e-12, "top area");
  expect_rel(patch_area(m, "wall"), 2 * H * R * std::sin(alpha / 2), 1e-12, "wall area");
  expect_rel(patch_area(m, "wedge_front"), H * R, 1e-12, "front area");
  expect_rel(patch_area(m, "wedge_back"), H * R, 1e-12, "back area");
  EXPECT_EQ(m.patch("orifice").size(), 6) << "nr = 44 puts 6 rings inside r_o";
  EXPECT_EQ(m.patch("wedge_front").size(), spec.nr * spec.nz);
  EXPECT_EQ(m.patch("wall").size(), spec.nz);

  auto n = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_normal);
  const Patch& front = m.patch("wedge_front");
  for (Index f = front.face_begin; f < front.face_end; ++f) {
    EXPECT_NEAR(n(f, 0), -std::sin(alpha / 2), 1e-12);
    EXPECT_NEAR(n(f, 1), -std::cos(alpha / 2), 1e-12);
  }
  check_csr_consistent(m);
  std::cout << "[wedge default] cells " << m.n_owned << ", volume rel. to true sector " << -deficit
            << ", orifice area rel. to true sector " << patch_area(m, "orifice") / (ro * ro * alpha / 2) - 1
            << ", max non-orthogonality " << max_non_orthogonality_deg(m) << " deg\n";
}

TEST(MeshBin, GradedWedgeKeepsTheOrificeRing) {
  WedgeBinSpec spec;
  spec.nr = 20;
  spec.nz = 15;
  spec.nr_orifice = 3;
  spec.radial_grading = 4.0;
  spec.vertical_grading = 0.25;
  spec.wedge_angle_deg = 30.0;
  const Mesh m = build_mesh(wedge_bin_source(spec));
  const Real R = 0.275, ro = 0.0375, H = 0.77, alpha = kPi / 6;
  EXPECT_LT(max_cell_closure_error(m), 1e-12);
  EXPECT_GT(min_volume(m), 0.0);
  expect_rel(m.total_volume(), H * R * R * std::sin(alpha) / 2, 1e-12, "graded volume");
  expect_rel(patch_area(m, "orifice"), ro * ro * std::sin(alpha) / 2, 1e-12, "graded orifice area");
  EXPECT_EQ(m.patch("orifice").size(), 3);
  EXPECT_EQ(m.patch("bottom").size(), 17);
  check_csr_consistent(m);
}

TEST(MeshBin, BadSpecsAreRejected) {
  WedgeBinSpec w;
  w.orifice_diameter = 0.6;
  EXPECT_THROW(wedge_bin_source(w), MeshError);
  w = WedgeBinSpec{};
  w.wedge_angle_deg = 0;
  EXPECT_THROW(wedge_bin_source(w), MeshError);
  w = WedgeBinSpec{};
  w.nr = 1;
  EXPECT_THROW(wedge_bin_source(w), MeshError);
  CylinderBinSpec c;
  c.core_fraction = 0.8;  // corners outside the orifice circle
  EXPECT_THROW(cylinder_bin_source(c), MeshError);
  c = CylinderBinSpec{};
  c.n_core = 1;
  EXPECT_THROW(cylinder_bin_source(c), MeshError);
  c = CylinderBinSpec{};
  c.radial_grading = -1;
  EXPECT_THROW(cylinder_bin_source(c), MeshError);
}

TEST(MeshBin, PaperCylinderIsClosedGoodAndWithinThePolygonalBound) {
  const CylinderBinSpec spec;  // the paper's bin at the default resolution
  const MeshSource src = cylinder_bin_source(spec);
  const Mesh m = build_mesh(src);
  const Real R = 0.275, ro = 0.0375, H = 0.77;
  const Index N = 4 * spec.n_core;
  const Real t = 2 * kPi / N;
  EXPECT_EQ(m.dim, 3);
  for (CellShape s : m.shapes) ASSERT_EQ(s, CellShape::Hex);
  EXPECT_LT(max_cell_closure_error(m), 1e-12);
  EXPECT_GT(min_volume(m), 0.0);
  EXPECT_EQ(m.find_patch("unassigned"), nullptr);

  const Real poly = 0.5 * N * std::sin(t);  // inscribed N-gon area / r^2
  expect_rel(m.total_volume(), H * poly * R * R, 1e-12, "volume vs inscribed polygon");
  expect_rel(patch_area(m, "orifice"), poly * ro * ro, 1e-12, "orifice area vs inscribed polygon");
  expect_rel(patch_area(m, "top"), poly * R * R, 1e-12, "top area");
  expect_rel(patch_area(m, "bottom"), poly * (R * R - ro * ro), 1e-12, "bottom area");
  expect_rel(patch_area(m, "wall"), H * N * 2 * R * std::sin(t / 2), 1e-12, "wall area");

  // Against the true cylinder: the deficit 1 - sin(t)/t lies in (0, t^2/6].
  const Real v_err = 1 - m.total_volume() / (kPi * R * R * H);
  const Real o_err = 1 - patch_area(m, "orifice") / (kPi * ro * ro);
  EXPECT_GT(v_err, 0.0);
  EXPECT_LE(v_err, t * t / 6);
  EXPECT_GT(o_err, 0.0);
  EXPECT_LE(o_err, t * t / 6);
  EXPECT_LE(1 - patch_area(m, "wall") / (2 * kPi * R * H), t * t / 24);

  const Real sj = min_hex_scaled_jacobian(src);
  const Real no = max_non_orthogonality_deg(m);
  EXPECT_GT(sj, 0.85);  // 0.858 measured; 0.707 for a plain square core
  EXPECT_LT(no, 25.0);  // 23.6 degrees measured, at the core corners
  check_csr_consistent(m);
  std::cout << "[cylinder default] cells " << m.n_owned << ", volume rel. error " << -v_err
            << ", orifice area rel. error " << -o_err << ", min scaled Jacobian " << sj
            << ", max non-orthogonality " << no << " deg\n";
}

TEST(MeshBin, GradedCylinderAndRefinementShrinkThePolygonalError) {
  Real last = 1;
  for (Index nc : {4, 8, 16}) {
    CylinderBinSpec spec;
    spec.n_core = nc;
    spec.n_ring = 6;
    spec.nz = 3;
    spec.radial_grading = 3.0;
    spec.vertical_grading = 0.5;
    const Mesh m = build_mesh(cylinder_bin_source(spec));
    const Real t = 2 * kPi / (4 * nc);
    EXPECT_LT(max_cell_closure_error(m), 1e-12) << nc;
    EXPECT_GT(min_volume(m), 0.0) << nc;
    const Real err = 1 - m.total_volume() / (kPi * 0.275 * 0.275 * 0.77);
    EXPECT_LE(err, t * t / 6) << nc;
    EXPECT_LT(err, last) << nc;
    last = err;
    const Real o = patch_area(m, "orifice");
    expect_rel(o, 0.5 * 4 * nc * std::sin(t) * 0.0375 * 0.0375, 1e-12, "orifice polygon");
    check_csr_consistent(m);
  }
}

// Not part of the suite (a timing): run with --gtest_also_run_disabled_tests.
TEST(MeshBin, DISABLED_TimeTwoMillionCellCylinder) {
  CylinderBinSpec spec;
  spec.n_core = 40;
  spec.n_ring = 80;
  spec.nz = 140;
  auto t0 = std::chrono::steady_clock::now();
  const MeshSource src = cylinder_bin_source(spec);
  auto t1 = std::chrono::steady_clock::now();
  const Mesh m = build_mesh(src);
  auto t2 = std::chrono::steady_clock::now();
  std::cout << "[cylinder 2M] cells " << m.n_owned << " faces " << m.n_faces << ", generate "
            << std::chrono::duration<double>(t1 - t0).count() << " s, build_mesh "
            << std::chrono::duration<double>(t2 - t1).count() << " s, closure " << max_cell_closure_error(m)
            << ", volume rel. error " << m.total_volume() / (kPi * 0.275 * 0.275 * 0.77) - 1 << "\n";
}
