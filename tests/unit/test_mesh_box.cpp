// SPDX-License-Identifier: BSD-3-Clause
// Box and line generators through the unstructured builder: closure, volumes, CSR consistency.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/generators.hpp"
#include "core/mesh.hpp"

using namespace granflow;

namespace {
void check_csr_consistent(const Mesh& m) {
  auto off = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_face_offsets);
  auto cf = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_faces);
  auto sg = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_face_sign);
  auto fc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_cells);
  std::vector<int> seen(m.n_faces, 0);
  for (Index c = 0; c < m.n_local; ++c)
    for (Index k = off(c); k < off(c + 1); ++k) {
      const Index f = cf(k);
      ASSERT_TRUE(fc(f, 0) == c || fc(f, 1) == c) << "cell " << c << " lists face " << f << " it does not touch";
      EXPECT_EQ(sg(k), fc(f, 0) == c ? 1.0 : -1.0);
      if (k > off(c)) {
        EXPECT_LT(cf(k - 1), f) << "faces of a cell are sorted";
      }
      ++seen[f];
    }
  for (Index f = 0; f < m.n_faces; ++f) EXPECT_EQ(seen[f], f < m.n_interior_faces ? 2 : 1) << "face " << f;
}
}  // namespace

TEST(MeshBox, ClosedCellsExactVolumeAndPatches) {
  BoxSpec b;
  b.n = {7, 5, 3};
  b.lo = {0.0, -1.0, 2.0};
  b.hi = {1.4, 1.5, 2.3};
  Mesh m = build_mesh(box_source(b));
  EXPECT_EQ(m.n_owned, 105);
  EXPECT_EQ(m.dim, 3);
  EXPECT_LT(max_cell_closure_error(m), 1e-12);
  EXPECT_NEAR(m.total_volume(), 1.4 * 2.5 * 0.3, 1e-12 * 1.05);
  EXPECT_EQ(m.n_interior_faces, 6 * 5 * 3 + 7 * 4 * 3 + 7 * 5 * 2);
  EXPECT_EQ(m.patch("xmin").size(), 15);
  EXPECT_EQ(m.patch("zmax").size(), 35);
  EXPECT_THROW(m.patch("nope"), MeshError);
  check_csr_consistent(m);
  auto n = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_normal);
  const Patch& p = m.patch("ymin");
  for (Index f = p.face_begin; f < p.face_end; ++f) EXPECT_NEAR(n(f, 1), -1.0, 1e-14);
}

TEST(MeshBox, LineAndRcmRenumberingKeepGeometry) {
  Mesh line = build_mesh(line_source(50, 0.0, 2.0, 0.01));
  EXPECT_EQ(line.dim, 1);
  EXPECT_NEAR(line.total_volume(), 0.02, 1e-15);
  EXPECT_EQ(line.patch("xmin").size(), 1);
  BoxSpec b;
  b.n = {9, 8, 1};
  Mesh a = build_mesh(box_source(b));
  Mesh r = build_mesh(renumber_rcm(box_source(b)));
  EXPECT_EQ(a.n_faces, r.n_faces);
  EXPECT_NEAR(a.total_volume(), r.total_volume(), 1e-14);
  check_csr_consistent(r);
}

TEST(MeshBox, InvertedCellIsRejectedNamingTheCell) {
  MeshSource s = box_source(BoxSpec{});
  // Swap bottom and top of cell 3: reversed orientation.
  Index* cn = &s.cell_nodes[s.cell_node_offsets[3]];
  for (int k = 0; k < 4; ++k) std::swap(cn[k], cn[k + 4]);
  try {
    build_mesh(s);
    FAIL() << "inverted cell accepted";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("cell 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("inverted"), std::string::npos) << e.what();
  }
}

TEST(MeshBox, DuplicateCellIsRejected) {
  MeshSource s = box_source(BoxSpec{});
  std::vector<Index> nodes(s.cell_nodes.begin(), s.cell_nodes.begin() + 8);
  s.shapes.push_back(CellShape::Hex);
  s.cell_nodes.insert(s.cell_nodes.end(), nodes.begin(), nodes.end());
  s.cell_node_offsets.push_back(static_cast<Index>(s.cell_nodes.size()));
  EXPECT_THROW(build_mesh(s), MeshError);
}
