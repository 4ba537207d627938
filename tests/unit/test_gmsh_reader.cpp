// SPDX-License-Identifier: BSD-3-Clause
// The Gmsh .msh 4.1 reader on shipped fixtures (a mixed-element cube, a tet bin) and on corrupted
// copies of them: each problem is a MeshError naming the file, the line and what is wrong, and
// random truncations/byte flips never escape as anything but MeshError.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/gmsh_reader.hpp"
#include "core/mesh.hpp"

using namespace granflow;

namespace {

const std::string kData = GRANFLOW_TEST_DATA;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::string join(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

std::size_t find_line(const std::vector<std::string>& lines, const std::string& what) {
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (lines[i] == what) return i;
  ADD_FAILURE() << "fixture has no line " << what;
  return 0;
}

std::vector<long long> ints(const std::string& line) {
  std::istringstream in(line);
  std::vector<long long> v;
  for (long long x; in >> x;) v.push_back(x);
  return v;
}

// Index of the header line of the first element block of type `type`.
std::size_t element_block(const std::vector<std::string>& lines, long long type) {
  std::size_t i = find_line(lines, "$Elements") + 1;
  const long long blocks = ints(lines[i])[0];
  ++i;
  for (long long b = 0; b < blocks; ++b) {
    const auto h = ints(lines[i]);
    if (h[2] == type) return i;
    i += 1 + static_cast<std::size_t>(h[3]);
  }
  ADD_FAILURE() << "fixture has no element block of type " << type;
  return 0;
}

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "granflow_" + name + ".msh";
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// Writes `text` to a file, reads it (and builds the mesh), and returns the MeshError message.
std::string error_of(const std::string& name, const std::string& text, bool build = false) {
  const std::string path = write_temp(name, text);
  try {
    MeshSource s = read_gmsh(path);
    if (build) build_mesh(s);
  } catch (const MeshError& e) {
    std::remove(path.c_str());
    return e.what();
  }
  std::remove(path.c_str());
  ADD_FAILURE() << name << ": accepted";
  return "";
}

void expect_has(const std::string& msg, const std::string& part) {
  EXPECT_NE(msg.find(part), std::string::npos) << "message '" << msg << "' lacks '" << part << "'";
}

Real patch_area(const Mesh& m, const std::string& name) {
  auto a = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_area);
  const Patch& p = m.patch(name);
  Real s = 0;
  for (Index f = p.face_begin; f < p.face_end; ++f) s += a(f);
  return s;
}

int count_shape(const Mesh& m, CellShape s) {
  int n = 0;
  for (CellShape t : m.shapes) n += t == s;
  return n;
}

}  // namespace

TEST(GmshReader, MixedCubeHasEveryShapeItsPatchesAndTheExactVolume) {
  const MeshSource src = read_gmsh(kData + "/box_mixed.msh");
  EXPECT_EQ(src.origin, kData + "/box_mixed.msh");
  EXPECT_EQ(src.points.size(), 109u);
  EXPECT_EQ(src.patch_names, (std::vector<std::string>{"bottom", "top", "sides"}));
  EXPECT_EQ(src.region_names, (std::vector<std::string>{"hexes", "prisms", "tets"}));
  const Mesh m = build_mesh(src);
  EXPECT_EQ(m.n_owned, 224);
  EXPECT_EQ(count_shape(m, CellShape::Hex), 8);
  EXPECT_EQ(count_shape(m, CellShape::Prism), 26);
  EXPECT_EQ(count_shape(m, CellShape::Tet), 186);
  EXPECT_EQ(count_shape(m, CellShape::Pyramid), 4);
  EXPECT_EQ(m.find_patch("unassigned"), nullptr) << "every boundary face is in a physical surface";
  EXPECT_EQ(m.patch("bottom").size(), 13 + 4);  // triangles under the prisms, quads under the hexes
  EXPECT_EQ(m.patch("top").size(), 28);
  EXPECT_EQ(m.patch("sides").size(), 77 + 26);
  EXPECT_LT(max_cell_closure_error(m), 1e-12);
  EXPECT_NEAR(m.total_volume(), 1.0, 1e-12);
  EXPECT_NEAR(patch_area(m, "bottom"), 1.0, 1e-12);
  EXPECT_NEAR(patch_area(m, "top"), 1.0, 1e-12);
  EXPECT_NEAR(patch_area(m, "sides"), 4.0, 1e-12);
  // Regions follow the physical volumes: hexes below x = 0.5, prisms beside them, tets above.
  auto reg = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_region);
  for (Index c = 0; c < m.n_owned; ++c) {
    const int want = m.shapes[c] == CellShape::Hex ? 0 : m.shapes[c] == CellShape::Prism ? 1 : 2;
    EXPECT_EQ(reg(c), want) << "cell " << c;
  }
}

TEST(GmshReader, TetBinIsClosedWithThePaperPatches) {
  const MeshSource src = read_gmsh(kData + "/bin_cylinder_tets.msh");
  const Mesh m = build_mesh(src);
  const Real R = 0.275, H = 0.77, ro = 0.0375;
  EXPECT_EQ(src.region_names, (std::vector<std::string>{"bin"}));
  EXPECT_EQ(m.find_patch("unassigned"), nullptr);
  for (const char* p : {"wall", "bottom", "orifice", "top"}) EXPECT_GT(m.patch(p).size(), 0) << p;
  EXPECT_LT(max_cell_closure_error(m), 1e-12);

  // The orifice patch is the polygon through its rim nodes (on the circle r_o), exactly.
  std::vector<Real> rim;
  const int orifice = 2;
  ASSERT_EQ(src.patch_names[orifice], "orifice");
  for (std::size_t f = 0; f < src.tagged_face_nodes.size(); ++f)
    if (src.tagged_face_patch[f] == orifice)
      for (Index n : src.tagged_face_nodes[f]) {
        const auto& x = src.points[n];
        if (std::fabs(std::hypot(x[0], x[1]) - ro) < 1e-9 * ro) rim.push_back(std::atan2(x[1], x[0]));
      }
  std::sort(rim.begin(), rim.end());
  rim.erase(std::unique(rim.begin(), rim.end()), rim.end());
  ASSERT_GE(rim.size(), 8u);
  Real poly = 0, longest = 0;
  for (std::size_t k = 0; k < rim.size(); ++k) {
    const Real d = (k + 1 < rim.size() ? rim[k + 1] : rim[0] + 2 * kPi) - rim[k];
    poly += 0.5 * ro * ro * std::sin(d);
    longest = std::max(longest, d);
  }
  EXPECT_NEAR(patch_area(m, "orifice") / poly, 1.0, 1e-12);
  // Against the true circle: each chord of angle d loses 1 - sin(d)/d <= d^2/6 of its sector.
  const Real o_err = 1 - patch_area(m, "orifice") / (kPi * ro * ro);
  EXPECT_GT(o_err, 0.0);
  EXPECT_LE(o_err, longest * longest / 6);
  // Flat facets inscribed in the wall: the volume is a little short of the cylinder's. With wall
  // edges ~0.12 m (about 15 chords round) the chord bound (2 pi/15)^2/6 is 2.9 %; 2.1 % measured.
  const Real v_err = 1 - m.total_volume() / (kPi * R * R * H);
  EXPECT_GT(v_err, 0.0);
  EXPECT_LT(v_err, 0.03);
  std::cout << "[tet bin] cells " << m.n_owned << ", volume rel. error " << -v_err << ", orifice area rel. error "
            << -o_err << " (" << rim.size() << " rim nodes)\n";
}

TEST(GmshReader, CorruptedCopiesAreRejectedWithFileLineAndReason) {
  const std::string good = slurp(kData + "/box_mixed.msh");
  ASSERT_FALSE(good.empty());
  const auto L = split_lines(good);

  {  // truncated inside $Elements
    const std::string msg = error_of("truncated", good.substr(0, good.size() * 3 / 4));
    expect_has(msg, "granflow_truncated.msh:");
    expect_has(msg, "truncated");
  }
  {  // a tet refers to a node that does not exist
    auto l = L;
    const std::size_t b = element_block(l, 4);
    auto e = ints(l[b + 1]);
    l[b + 1] = std::to_string(e[0]) + " " + std::to_string(e[1]) + " 99999 " + std::to_string(e[3]) + " " +
               std::to_string(e[4]);
    const std::string msg = error_of("bad_node", join(l));
    expect_has(msg, ":" + std::to_string(b + 2) + ": ");
    expect_has(msg, "refers to node 99999");
  }
  {  // an inverted tet: the reader accepts it, build_mesh names the cell
    auto l = L;
    const std::size_t b = element_block(l, 4);
    auto e = ints(l[b + 1]);
    l[b + 1] = std::to_string(e[0]) + " " + std::to_string(e[2]) + " " + std::to_string(e[1]) + " " +
               std::to_string(e[3]) + " " + std::to_string(e[4]);
    const std::string msg = error_of("inverted", join(l), true);
    expect_has(msg, "granflow_inverted.msh");
    expect_has(msg, "inverted");
    expect_has(msg, "cell ");
  }
  {  // the same element line twice (counts adjusted so that only the duplicate is wrong)
    auto l = L;
    const std::size_t h = find_line(l, "$Elements") + 1;
    auto eh = ints(l[h]);
    l[h] = std::to_string(eh[0]) + " " + std::to_string(eh[1] + 1) + " " + std::to_string(eh[2]) + " " +
           std::to_string(eh[3]);
    const std::size_t b = element_block(l, 4);
    auto bh = ints(l[b]);
    l[b] = std::to_string(bh[0]) + " " + std::to_string(bh[1]) + " 4 " + std::to_string(bh[3] + 1);
    l.insert(l.begin() + static_cast<long>(b) + 2, l[b + 1]);
    const std::string msg = error_of("duplicate_tag", join(l));
    expect_has(msg, ":" + std::to_string(b + 3) + ": ");
    expect_has(msg, "element tag " + std::to_string(ints(l[b + 1])[0]) + " is defined twice");
    // Same cell under a new tag: the reader cannot know, build_mesh finds the shared faces.
    auto e = ints(l[b + 1]);
    l[b + 2] = "100000 " + std::to_string(e[1]) + " " + std::to_string(e[2]) + " " + std::to_string(e[3]) + " " +
               std::to_string(e[4]);
    expect_has(error_of("duplicate_cell", join(l), true), "duplicate cells");
  }
  {  // wrong version, binary
    auto l = L;
    l[1] = "2.2 0 8";
    const std::string msg = error_of("version", join(l));
    expect_has(msg, "granflow_version.msh:2:");
    expect_has(msg, "version 2.2 is not supported");
    l[1] = "4.1 1 8";
    expect_has(error_of("binary", join(l)), "binary");
  }
  {  // NaN coordinate (line n+4 holds the first node's x y z)
    auto l = L;
    const std::size_t n = find_line(l, "$Nodes");
    ASSERT_EQ(l[n + 4], "0 0 0");
    l[n + 4] = "nan 0 0";
    const std::string msg = error_of("nan", join(l));
    expect_has(msg, ":" + std::to_string(n + 5) + ": ");
    expect_has(msg, "not finite");
  }
  {  // missing $Elements, missing $Nodes
    auto l = L;
    const std::size_t b = find_line(l, "$Elements"), e = find_line(l, "$EndElements");
    l.erase(l.begin() + static_cast<long>(b), l.begin() + static_cast<long>(e) + 1);
    expect_has(error_of("no_elements", join(l)), "no $Elements section");
    auto l2 = L;
    const std::size_t nb = find_line(l2, "$Nodes"), ne = find_line(l2, "$EndNodes");
    l2.erase(l2.begin() + static_cast<long>(nb), l2.begin() + static_cast<long>(ne) + 1);
    expect_has(error_of("no_nodes", join(l2)), "$Elements before $Nodes");
  }
  {  // high-order and unknown element types
    auto l = L;
    const std::size_t b = element_block(l, 4);
    auto bh = ints(l[b]);
    l[b] = std::to_string(bh[0]) + " " + std::to_string(bh[1]) + " 11 " + std::to_string(bh[3]);
    const std::string msg = error_of("tet10", join(l));
    expect_has(msg, ":" + std::to_string(b + 1) + ": ");
    expect_has(msg, "10-node tetrahedron");
    expect_has(msg, "high-order");
    l[b] = std::to_string(bh[0]) + " " + std::to_string(bh[1]) + " 93 " + std::to_string(bh[3]);
    expect_has(error_of("type93", join(l)), "element type 93 is not supported");
  }
  {  // a node count the file cannot hold: an error, not an allocation
    auto l = L;
    const std::size_t n = find_line(l, "$Nodes");
    l[n + 1] = "75 999999999999 1 109";
    expect_has(error_of("huge_count", join(l)), "cannot fit");
  }
  {  // a node tag defined twice
    auto l = L;
    const std::size_t n = find_line(l, "$Nodes");
    // Block 2's single node (tag 2) renamed to 1, which block 1 already defines.
    ASSERT_EQ(l[n + 6], "2");
    l[n + 6] = "1";
    expect_has(error_of("dup_node", join(l)), "node tag 1 is defined twice");
  }
  EXPECT_NE(error_of("missing", "").find("empty file"), std::string::npos);
  try {
    read_gmsh(kData + "/no_such_file.msh");
    ADD_FAILURE() << "missing file accepted";
  } catch (const MeshError& e) {
    expect_has(e.what(), "cannot open");
  }
}

TEST(GmshReader, SurfaceOnlyMeshIsRejected) {
  const std::string text =
      "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
      "$Nodes\n1 3 1 3\n2 1 0 3\n1\n2\n3\n0 0 0\n1 0 0\n0 1 0\n$EndNodes\n"
      "$Elements\n1 1 1 1\n2 1 2 1\n1 1 2 3\n$EndElements\n";
  try {
    parse_gmsh(text, "tri.msh");
    ADD_FAILURE() << "surface mesh accepted";
  } catch (const MeshError& e) {
    expect_has(e.what(), "tri.msh:14: no 3D elements");
  }
}

TEST(GmshReader, NonContiguousTagsAndSkippedSectionsAreFine) {
  // One tet with sparse node tags, an unknown section, no $Entities: region "bulk", no patches.
  const std::string text =
      "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Comments\nanything $Nodes here\n$EndComments\n"
      "$Nodes\n1 4 5 900000000000\n3 1 0 4\n5\n70\n9000\n900000000000\n"
      "0 0 0\n1 0 0\n0 1 0\n0 0 1\n$EndNodes\n"
      "$Elements\n1 1 7 7\n3 1 4 1\n7 5 70 9000 900000000000\n$EndElements\n";
  const MeshSource s = parse_gmsh(text, "tet.msh");
  ASSERT_EQ(s.n_cells(), 1);
  EXPECT_EQ(s.cell_nodes, (std::vector<Index>{0, 1, 2, 3}));
  EXPECT_EQ(s.region_names, (std::vector<std::string>{"bulk"}));
  const Mesh m = build_mesh(s);
  EXPECT_NEAR(m.total_volume(), 1.0 / 6.0, 1e-15);
  EXPECT_EQ(m.patch("unassigned").size(), 4);
}

// A small deterministic fuzz: truncations and byte flips of the good fixture. Whatever happens,
// only MeshError may leave the reader, and an accepted file either builds or fails with MeshError.
TEST(GmshReader, GarbageNeverEscapesAsAnythingButMeshError) {
  const std::string good = slurp(kData + "/box_mixed.msh");
  std::mt19937 rng(12345);
  int rejected = 0, accepted = 0;
  auto attempt = [&](const std::string& text) {
    try {
      MeshSource s = parse_gmsh(text, "fuzz.msh");
      ++accepted;
      try {
        build_mesh(s);
      } catch (const MeshError&) {
      }
    } catch (const MeshError& e) {
      ++rejected;
      ASSERT_EQ(std::string(e.what()).rfind("fuzz.msh", 0), 0u) << e.what();
    } catch (const std::exception& e) {
      FAIL() << "non-MeshError escaped: " << e.what();
    }
  };
  for (int i = 0; i < 300; ++i) attempt(good.substr(0, rng() % good.size()));
  const char junk[] = {'0', '9', '-', ' ', '\n', '$', '"', 'e', '.', '\0', '\xff', 'n'};
  for (int i = 0; i < 600; ++i) {
    std::string t = good;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < flips; ++k) t[rng() % t.size()] = junk[rng() % sizeof(junk)];
    attempt(t);
  }
  EXPECT_GT(rejected, 300);
  std::cout << "[fuzz] rejected " << rejected << ", accepted " << accepted << "\n";
}

// Fixtures of tests/data/meshes (make_test_meshes.py): a hex listed twice, a boundary quad tagged
// in two patches. Renumbering must keep every cell exactly once (it used to repeat the duplicated
// pair), and the double tag must be refused rather than resolved by sort order.
TEST(GmshReader, DuplicatedCellSurvivesRenumberingOnceAndIsRefused) {
  const MeshSource src = read_gmsh(kData + "/meshes/duplicate_cell.msh");
  const MeshSource rcm = renumber_rcm(src);
  ASSERT_EQ(rcm.n_cells(), src.n_cells());
  std::vector<Index> a(src.cell_nodes.begin(), src.cell_nodes.end()), b(rcm.cell_nodes.begin(), rcm.cell_nodes.end());
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_EQ(a, b);  // the same cells, reordered
  try {
    build_mesh(rcm);
    FAIL() << "duplicate cell accepted";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("shared by 3 cells"), std::string::npos) << e.what();
  }
}

TEST(GmshReader, BoundaryFaceTaggedInTwoPatchesIsRefused) {
  const MeshSource src = read_gmsh(kData + "/meshes/duplicate_face.msh");
  try {
    build_mesh(src);
    FAIL() << "doubly tagged face accepted";
  } catch (const MeshError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("tagged twice"), std::string::npos) << w;
    EXPECT_NE(w.find("'xmin' and 'xmax'"), std::string::npos) << w;
  }
}
