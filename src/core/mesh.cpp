// SPDX-License-Identifier: BSD-3-Clause
// Mesh construction: face matching, orientation, geometry, patches and the device CSR map.
#include "core/mesh.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <numeric>
#include <sstream>

#include <Kokkos_Sort.hpp>

#include <cstdint>

#include "core/error.hpp"

namespace granflow {

namespace {

using Vec3 = std::array<Real, 3>;

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Real dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Local faces of each shape, listed so that the right-hand normal points out of a cell with
// Gmsh/VTK node ordering.
const std::vector<std::vector<int>>& local_faces(CellShape s) {
  static const std::vector<std::vector<int>> tet{{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  static const std::vector<std::vector<int>> pyr{{0, 3, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};
  static const std::vector<std::vector<int>> pri{{0, 2, 1}, {3, 4, 5}, {0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}};
  static const std::vector<std::vector<int>> hex{{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                  {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  switch (s) {
    case CellShape::Tet: return tet;
    case CellShape::Pyramid: return pyr;
    case CellShape::Prism: return pri;
    case CellShape::Hex: return hex;
  }
  return hex;
}

struct FaceGeom {
  Vec3 area_vec{0, 0, 0};
  Vec3 centroid{0, 0, 0};
};

// Polygon split into triangles around the node mean: exact area vector for planar faces, and a
// closed surface for warped ones (so cells stay closed to round-off).
FaceGeom polygon_geometry(const std::vector<Vec3>& p) {
  FaceGeom g;
  Vec3 c{0, 0, 0};
  for (const auto& q : p)
    for (int d = 0; d < 3; ++d) c[d] += q[d] / static_cast<Real>(p.size());
  if (p.size() == 3) {
    g.area_vec = cross(sub(p[1], p[0]), sub(p[2], p[0]));
    for (int d = 0; d < 3; ++d) g.area_vec[d] *= 0.5;
    g.centroid = c;
    return g;
  }
  Real asum = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Vec3& a = p[k];
    const Vec3& b = p[(k + 1) % p.size()];
    Vec3 av = cross(sub(a, c), sub(b, c));
    for (int d = 0; d < 3; ++d) av[d] *= 0.5;
    const Real am = std::sqrt(dot(av, av));
    for (int d = 0; d < 3; ++d) {
      g.area_vec[d] += av[d];
      g.centroid[d] += am * (a[d] + b[d] + c[d]) / 3.0;
    }
    asum += am;
  }
  for (int d = 0; d < 3; ++d) g.centroid[d] = asum > 0 ? g.centroid[d] / asum : c[d];
  return g;
}

struct FaceKey {
  std::array<Index, 4> n;  // sorted node ids, -1 padded (triangles)
  Index cell;
  int local;
  bool operator<(const FaceKey& o) const {
    if (n != o.n) return n < o.n;
    return cell < o.cell;
  }
};

FaceKey make_key(std::vector<Index> nodes, Index cell, int local) {
  std::sort(nodes.begin(), nodes.end());
  FaceKey k{{-1, -1, -1, -1}, cell, local};
  // Triangles pad at the end with -1; sort puts -1 first, so keep padding last explicitly.
  for (std::size_t i = 0; i < nodes.size(); ++i) k.n[i] = nodes[i];
  return k;
}

std::string cell_where(const MeshSource& src, Index c, const Vec3& x) {
  std::ostringstream os;
  os << src.origin << ": cell " << c << " at (" << x[0] << ", " << x[1] << ", " << x[2] << ")";
  return os.str();
}

// Structural checks on a source before any indexing with its node lists.
void validate_source(const MeshSource& src) {
  const Index nc = src.n_cells();
  if (nc <= 0) throw MeshError(src.origin + ": the mesh has no cells");
  if (static_cast<Index>(src.cell_node_offsets.size()) != nc + 1)
    throw MeshError(src.origin + ": inconsistent cell node offsets");
  const Index np = static_cast<Index>(src.points.size());
  for (Index c = 0; c < nc; ++c) {
    const Index b = src.cell_node_offsets[c], e = src.cell_node_offsets[c + 1];
    if (e - b != shape_nodes(src.shapes[c]))
      throw MeshError(src.origin + ": cell " + std::to_string(c) + " has " + std::to_string(e - b) +
                      " nodes, its shape needs " + std::to_string(shape_nodes(src.shapes[c])));
    for (Index k = b; k < e; ++k)
      if (src.cell_nodes[k] < 0 || src.cell_nodes[k] >= np)
        throw MeshError(src.origin + ": cell " + std::to_string(c) + " refers to node " +
                        std::to_string(src.cell_nodes[k]) + ", outside 0.." + std::to_string(np - 1));
  }

  if (src.tagged_face_nodes.size() != src.tagged_face_patch.size())
    throw MeshError(src.origin + ": " + std::to_string(src.tagged_face_nodes.size()) + " tagged boundary faces but " +
                    std::to_string(src.tagged_face_patch.size()) + " patch tags");
  for (std::size_t t = 0; t < src.tagged_face_nodes.size(); ++t) {
    const auto& tf = src.tagged_face_nodes[t];
    if (tf.size() != 3 && tf.size() != 4)
      throw MeshError(src.origin + ": tagged boundary face " + std::to_string(t) + " has " + std::to_string(tf.size()) +
                      " nodes; only triangles and quadrilaterals bound the supported cells");
    for (Index n : tf)
      if (n < 0 || n >= np)
        throw MeshError(src.origin + ": tagged boundary face " + std::to_string(t) + " refers to node " +
                        std::to_string(n) + ", outside 0.." + std::to_string(np - 1));
    if (src.tagged_face_patch[t] < 0 || src.tagged_face_patch[t] >= static_cast<int>(src.patch_names.size()))
      throw MeshError(src.origin + ": tagged boundary face " + std::to_string(t) + " has patch index " +
                      std::to_string(src.tagged_face_patch[t]) + " but there are " +
                      std::to_string(src.patch_names.size()) + " patch names");
  }
  if (!src.cell_region.empty()) {
    if (static_cast<Index>(src.cell_region.size()) != nc)
      throw MeshError(src.origin + ": " + std::to_string(src.cell_region.size()) + " cell regions for " +
                      std::to_string(nc) + " cells");
    for (Index c = 0; c < nc; ++c)
      if (src.cell_region[c] < 0 || src.cell_region[c] >= static_cast<int>(src.region_names.size()))
        throw MeshError(src.origin + ": cell " + std::to_string(c) + " has region " + std::to_string(src.cell_region[c]) +
                        " but only " + std::to_string(src.region_names.size()) + " regions are named");
  }

}

// Every cell face keyed by its sorted nodes and sorted, so equal neighbours are the same face.
std::vector<FaceKey> sorted_face_keys(const MeshSource& src) {
  const Index nc = src.n_cells();
  std::vector<FaceKey> keys;
  keys.reserve(static_cast<std::size_t>(nc) * 6);
  std::vector<Index> fn;
  for (Index c = 0; c < nc; ++c) {
    const Index* cn = &src.cell_nodes[src.cell_node_offsets[c]];
    const auto& lf = local_faces(src.shapes[c]);
    for (int l = 0; l < static_cast<int>(lf.size()); ++l) {
      fn.clear();
      for (int k : lf[l]) fn.push_back(cn[k]);
      keys.push_back(make_key(fn, c, l));
    }
  }
  std::sort(keys.begin(), keys.end());
  return keys;
}

// Two cells that are the same cell: the same set of nodes (in any order), or the same centroid
// and volume (coincident copies on duplicated nodes). The face-sharing test in build_mesh finds a
// duplicate only where a third cell shares one of its faces; a duplicated cell with only boundary
// faces, or one whose copy lists its nodes in another order, passes it. Distinct cells of a
// conforming mesh have distinct interiors, so neither test refuses a valid mesh.
void reject_coincident_cells(const MeshSource& src, const std::vector<Real>& vsum, const std::vector<Vec3>& csum,
                             Real vmax) {
  const Index nc = src.n_cells();
  auto fail = [&](Index a, Index b, const char* how) {
    if (a > b) std::swap(a, b);
    std::ostringstream os;
    os << src.origin << ": cells " << a << " and " << b << " " << how << ": duplicate (coincident) cells";
    throw MeshError(os.str());
  };
  // Same node set: cells ordered by a hash of their sorted nodes, equal hashes compared exactly.
  {
    std::vector<std::pair<std::uint64_t, Index>> h(static_cast<std::size_t>(nc));
    std::vector<Index> a, b;
    auto sorted_nodes = [&](Index c, std::vector<Index>& out) {
      out.assign(src.cell_nodes.begin() + src.cell_node_offsets[c], src.cell_nodes.begin() + src.cell_node_offsets[c + 1]);
      std::sort(out.begin(), out.end());
    };
    for (Index c = 0; c < nc; ++c) {
      sorted_nodes(c, a);
      std::uint64_t x = 1469598103934665603ull;
      for (Index n : a) x = (x ^ static_cast<std::uint64_t>(n)) * 1099511628211ull;
      h[static_cast<std::size_t>(c)] = {x, c};
    }
    std::sort(h.begin(), h.end());
    for (std::size_t i = 0; i < h.size();) {
      std::size_t j = i + 1;
      while (j < h.size() && h[j].first == h[i].first) ++j;
      for (std::size_t p = i; p < j; ++p)
        for (std::size_t q = p + 1; q < j; ++q) {
          sorted_nodes(h[p].second, a);
          sorted_nodes(h[q].second, b);
          if (a == b) fail(h[p].second, h[q].second, "have the same nodes");
        }
      i = j;
    }
  }
  // Same centroid and volume, to 1e-9 of the largest cell's size.
  {
    const Real len = std::cbrt(vmax);
    const Real q = 1e-9 * len;
    using Key = std::array<Real, 3>;
    std::vector<std::pair<Key, Index>> k(static_cast<std::size_t>(nc));
    for (Index c = 0; c < nc; ++c) {
      Key key{};
      for (int d = 0; d < 3; ++d) key[d] = std::nearbyint(csum[c][d] / vsum[c] / q);
      k[static_cast<std::size_t>(c)] = {key, c};
    }
    std::sort(k.begin(), k.end());
    for (std::size_t i = 0; i + 1 < k.size(); ++i)
      if (k[i].first == k[i + 1].first) {
        const Index a = k[i].second, b = k[i + 1].second;
        if (std::fabs(vsum[a] - vsum[b]) <= 1e-9 * std::max(vsum[a], vsum[b]))
          fail(a, b, "have the same centroid and volume");
      }
  }
}

}  // namespace

void MeshSource::add_cell(CellShape s, std::initializer_list<Index> nodes, int region) {
  shapes.push_back(s);
  for (Index n : nodes) cell_nodes.push_back(n);
  cell_node_offsets.push_back(static_cast<Index>(cell_nodes.size()));
  if (region != 0 || !cell_region.empty()) {
    cell_region.resize(shapes.size() - 1, 0);
    cell_region.push_back(region);
  }
}

const Patch* Mesh::find_patch(const std::string& name) const {
  for (const auto& p : patches)
    if (p.name == name) return &p;
  return nullptr;
}

const Patch& Mesh::patch(const std::string& name) const {
  if (const Patch* p = find_patch(name)) return *p;
  std::string names;
  for (const auto& p : patches) names += (names.empty() ? "" : ", ") + p.name;
  throw MeshError(origin + ": no boundary patch named '" + name + "' (patches: " + names + ")");
}

Real Mesh::total_volume() const {
  Real v = 0;
  for (Index c = 0; c < n_owned; ++c) v += cell_volume_host(c);
  return v;
}

std::size_t Mesh::device_bytes() const {
  return cell_volume.span() * sizeof(Real) + cell_centroid.span() * sizeof(Real) +
         cell_region.span() * sizeof(Index) + face_area.span() * sizeof(Real) +
         face_normal.span() * sizeof(Real) + face_centroid.span() * sizeof(Real) +
         face_cells.span() * sizeof(Index) + cell_face_offsets.span() * sizeof(Index) +
         cell_faces.span() * sizeof(Index) + cell_face_sign.span() * sizeof(Real);
}

HostGeometry::HostGeometry(Index nf, Index nc)
    : area("granflow::face_area_h", nf),
      normal("granflow::face_normal_h", nf),
      face_centroid("granflow::face_centroid_h", nf),
      face_cells("granflow::face_cells_h", nf),
      volume("granflow::cell_volume_h", nc),
      cell_centroid("granflow::cell_centroid_h", nc),
      region("granflow::cell_region_h", nc) {}

void HostGeometry::upload(Mesh& m) const {
  const Index nf = static_cast<Index>(area.extent(0)), nc = static_cast<Index>(volume.extent(0));
  m.face_area = ScalarField(GF_LABEL("face_area"), nf);
  m.face_normal = VecField(GF_LABEL("face_normal"), nf);
  m.face_centroid = VecField(GF_LABEL("face_centroid"), nf);
  m.face_cells = FaceCellsView(GF_LABEL("face_cells"), nf);
  m.cell_volume = ScalarField(GF_LABEL("cell_volume"), nc);
  m.cell_centroid = VecField(GF_LABEL("cell_centroid"), nc);
  m.cell_region = IndexView(GF_LABEL("cell_region"), nc);
  Kokkos::deep_copy(m.face_area, area);
  Kokkos::deep_copy(m.face_normal, normal);
  Kokkos::deep_copy(m.face_centroid, face_centroid);
  Kokkos::deep_copy(m.face_cells, face_cells);
  Kokkos::deep_copy(m.cell_volume, volume);
  Kokkos::deep_copy(m.cell_centroid, cell_centroid);
  Kokkos::deep_copy(m.cell_region, region);
  m.cell_volume_host = volume;
  m.cell_centroid_host = cell_centroid;
  build_cell_face_map(m);
}

// One 64-bit key (cell * n_faces + face) per cell-face incidence, sorted; each cell's run of keys
// is its face list in ascending face order, and a cell's offset is where its run starts. The result
// does not depend on thread order, so every later gather is deterministic.
void build_cell_face_map(Mesh& m) {
  const Index nl = m.n_local, nf = m.n_faces;
  auto fc = m.face_cells;
  Index ni = 0;  // faces with a neighbour (interior, or shared with a ghost cell)
  Kokkos::parallel_reduce(
      GF_LABEL("csr_count"), CellPolicy(0, nf), KOKKOS_LAMBDA(const Index f, Index& n) { n += fc(f, 1) >= 0 ? 1 : 0; },
      ni);
  const Index total = nf + ni;
  Kokkos::View<std::int64_t*, MemSpace> ckeys(Kokkos::view_alloc(GF_LABEL("csr_keys"), Kokkos::WithoutInitializing),
                                             total);
  const std::int64_t nf64 = nf;
  // Owner incidences [0, nf); neighbour incidences packed after them in face order.
  IndexView nslot(GF_LABEL("csr_neighbour_slot"), nf + 1);
  Kokkos::parallel_scan(
      GF_LABEL("csr_neighbour_slots"), CellPolicy(0, nf), KOKKOS_LAMBDA(const Index f, Index& acc, const bool final) {
        if (final) nslot(f) = acc;
        acc += fc(f, 1) >= 0 ? 1 : 0;
      });
  Kokkos::parallel_for(
      GF_LABEL("csr_keys"), CellPolicy(0, nf), KOKKOS_LAMBDA(const Index f) {
        ckeys(f) = static_cast<std::int64_t>(fc(f, 0)) * nf64 + f;
        if (fc(f, 1) >= 0) ckeys(nf + nslot(f)) = static_cast<std::int64_t>(fc(f, 1)) * nf64 + f;
      });
  Kokkos::sort(ckeys);
  IndexView offsets(GF_LABEL("cell_face_offsets"), nl + 1);
  IndexView faces(Kokkos::view_alloc(GF_LABEL("cell_faces"), Kokkos::WithoutInitializing), total);
  SignView signs(Kokkos::view_alloc(GF_LABEL("cell_face_sign"), Kokkos::WithoutInitializing), total);
  Kokkos::parallel_for(
      GF_LABEL("csr_fill"), CellPolicy(0, total), KOKKOS_LAMBDA(const Index i) {
        const Index c = static_cast<Index>(ckeys(i) / nf64);
        const Index f = static_cast<Index>(ckeys(i) % nf64);
        faces(i) = f;
        signs(i) = fc(f, 0) == c ? 1.0 : -1.0;
        const Index prev = i > 0 ? static_cast<Index>(ckeys(i - 1) / nf64) : -1;
        for (Index cc = prev + 1; cc <= c; ++cc) offsets(cc) = i;  // cells without faces get empty runs
        if (i == total - 1)
          for (Index cc = c + 1; cc <= nl; ++cc) offsets(cc) = total;
      });
  m.cell_face_offsets = offsets;
  m.cell_faces = faces;
  m.cell_face_sign = signs;
}

Mesh build_mesh(const MeshSource& src) {
  validate_source(src);
  const Index nc = src.n_cells();

  // 1. All cell faces, keyed by their sorted nodes; matching keys are the same face.
  std::vector<FaceKey> keys = sorted_face_keys(src);

  struct RawFace {
    Index owner, neigh;
    int local;  // local face of the owner (defines node order, so the normal points out of owner)
    int patch;
  };
  std::vector<RawFace> interior, boundary;
  interior.reserve(keys.size() / 2);
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j].n == keys[i].n) ++j;
    if (j - i > 2) {
      std::ostringstream os;
      os << src.origin << ": a face is shared by " << (j - i) << " cells (";
      for (std::size_t k = i; k < j; ++k) os << (k > i ? ", " : "") << keys[k].cell;
      os << "): duplicate cells or faces";
      throw MeshError(os.str());
    }
    if (j - i == 2) {
      if (keys[i].cell == keys[i + 1].cell)
        throw MeshError(src.origin + ": cell " + std::to_string(keys[i].cell) +
                        " has the same face twice (degenerate cell)");
      interior.push_back({keys[i].cell, keys[i + 1].cell, keys[i].local, -1});
    } else {
      boundary.push_back({keys[i].cell, -1, keys[i].local, -1});
    }
    i = j;
  }
  std::sort(interior.begin(), interior.end(), [](const RawFace& a, const RawFace& b) {
    return a.owner != b.owner ? a.owner < b.owner : a.neigh < b.neigh;
  });

  auto face_points = [&](const RawFace& f, std::vector<Vec3>& pts, std::vector<Index>& nodes) {
    const Index* cn = &src.cell_nodes[src.cell_node_offsets[f.owner]];
    pts.clear();
    nodes.clear();
    for (int k : local_faces(src.shapes[f.owner])[f.local]) {
      pts.push_back(src.points[cn[k]]);
      nodes.push_back(cn[k]);
    }
  };

  // 2. Boundary faces to patches.
  std::vector<std::string> patch_names = src.patch_names;
  std::vector<Vec3> pts;
  std::vector<Index> nodes;
  {
    std::vector<FaceKey> tagged;
    for (std::size_t t = 0; t < src.tagged_face_nodes.size(); ++t) {
      tagged.push_back(make_key(src.tagged_face_nodes[t], 0, src.tagged_face_patch[t]));
    }
    std::sort(tagged.begin(), tagged.end());
    for (std::size_t t = 1; t < tagged.size(); ++t)
      if (tagged[t].n == tagged[t - 1].n) {
        const auto name = [&](int p) { return p < static_cast<int>(patch_names.size()) ? patch_names[p] : std::to_string(p); };
        std::ostringstream os;
        Vec3 x{0, 0, 0};
        int nv = 0;
        for (Index v : tagged[t].n)
          if (v >= 0) {
            for (int d = 0; d < 3; ++d) x[d] += src.points[v][d];
            ++nv;
          }
        os << src.origin << ": the boundary face at (" << x[0] / nv << ", " << x[1] / nv << ", " << x[2] / nv
           << ") is tagged twice, in patches '" << name(tagged[t - 1].local) << "' and '" << name(tagged[t].local)
           << "': duplicate boundary faces";
        throw MeshError(os.str());
      }
    int default_patch = -1;
    for (auto& f : boundary) {
      face_points(f, pts, nodes);
      if (!tagged.empty()) {
        FaceKey k = make_key(nodes, 0, 0);
        auto it = std::lower_bound(tagged.begin(), tagged.end(), k,
                                   [](const FaceKey& a, const FaceKey& b) { return a.n < b.n; });
        if (it != tagged.end() && it->n == k.n) f.patch = it->local;
      }
      if (f.patch < 0 && src.classify) {  // untagged faces fall back to the classifier, if any
        const FaceGeom g = polygon_geometry(pts);
        const Real a = std::sqrt(dot(g.area_vec, g.area_vec));
        const Vec3 n{g.area_vec[0] / a, g.area_vec[1] / a, g.area_vec[2] / a};
        f.patch = src.classify(g.centroid, n);
      }
      if (f.patch < 0) {
        if (default_patch < 0) {
          patch_names.push_back("unassigned");
          default_patch = static_cast<int>(patch_names.size()) - 1;
        }
        f.patch = default_patch;
      }
      if (f.patch >= static_cast<int>(patch_names.size()))
        throw MeshError(src.origin + ": boundary face assigned to unknown patch index " + std::to_string(f.patch));
    }
  }
  std::stable_sort(boundary.begin(), boundary.end(), [](const RawFace& a, const RawFace& b) {
    return a.patch != b.patch ? a.patch < b.patch : a.owner < b.owner;
  });

  Mesh m;
  m.origin = src.origin;
  m.dim = src.dim;
  m.n_owned = nc;
  m.n_local = nc;
  m.n_interior_faces = static_cast<Index>(interior.size());
  m.n_faces = static_cast<Index>(interior.size() + boundary.size());
  m.region_names = src.region_names;
  m.points = src.points;
  m.shapes = src.shapes;
  m.cell_node_offsets = src.cell_node_offsets;
  m.cell_nodes = src.cell_nodes;
  for (std::size_t p = 0; p < patch_names.size(); ++p) {
    Patch pa;
    pa.name = patch_names[p];
    pa.face_begin = m.n_interior_faces;
    while (pa.face_begin < m.n_faces && boundary[pa.face_begin - m.n_interior_faces].patch < static_cast<int>(p))
      ++pa.face_begin;
    pa.face_end = pa.face_begin;
    while (pa.face_end < m.n_faces && boundary[pa.face_end - m.n_interior_faces].patch == static_cast<int>(p))
      ++pa.face_end;
    m.patches.push_back(pa);
  }

  // 3. Geometry on the host (once, at load), then copied to the device.
  const Index nf = m.n_faces;
  HostGeometry hg(nf, nc);

  // Cell volume and centroid from tetrahedra (node mean, face triangle); the same triangles as
  // the face geometry, so the divergence theorem holds exactly per cell.
  std::vector<Vec3> cmean(nc, Vec3{0, 0, 0});
  for (Index c = 0; c < nc; ++c) {
    const Index b = src.cell_node_offsets[c], e = src.cell_node_offsets[c + 1];
    for (Index k = b; k < e; ++k)
      for (int d = 0; d < 3; ++d) cmean[c][d] += src.points[src.cell_nodes[k]][d] / (e - b);
    hg.region(c) = src.cell_region.empty() ? 0 : src.cell_region[c];
  }
  std::vector<Real> vsum(nc, 0.0);
  std::vector<Vec3> csum(nc, Vec3{0, 0, 0});
  for (Index c = 0; c < nc; ++c) {
    const Index* cn = &src.cell_nodes[src.cell_node_offsets[c]];
    for (const auto& lf : local_faces(src.shapes[c])) {
      pts.clear();
      for (int k : lf) pts.push_back(src.points[cn[k]]);
      Vec3 g{0, 0, 0};
      for (const auto& q : pts)
        for (int d = 0; d < 3; ++d) g[d] += q[d] / pts.size();
      const std::size_t nt = pts.size() == 3 ? 1 : pts.size();
      for (std::size_t t = 0; t < nt; ++t) {
        const Vec3& a = pts.size() == 3 ? pts[0] : pts[t];
        const Vec3& b = pts.size() == 3 ? pts[1] : pts[(t + 1) % pts.size()];
        const Vec3& cc = pts.size() == 3 ? pts[2] : g;
        const Real v = dot(sub(a, cmean[c]), cross(sub(b, cmean[c]), sub(cc, cmean[c]))) / 6.0;
        vsum[c] += v;
        for (int d = 0; d < 3; ++d) csum[c][d] += v * (a[d] + b[d] + cc[d] + cmean[c][d]) / 4.0;
      }
    }
  }
  Real vmax = 0;
  for (Index c = 0; c < nc; ++c) vmax = std::max(vmax, std::fabs(vsum[c]));
  for (Index c = 0; c < nc; ++c) {
    if (!(vsum[c] > 1e-14 * vmax) || !std::isfinite(vsum[c])) {
      std::ostringstream os;
      os << cell_where(src, c, cmean[c]) << " has volume " << vsum[c]
         << (vsum[c] < 0 ? " (inverted: node ordering is reversed)" : " (degenerate)");
      throw MeshError(os.str());
    }
    hg.volume(c) = vsum[c];
    for (int d = 0; d < 3; ++d) hg.cell_centroid(c, d) = csum[c][d] / vsum[c];
  }
  reject_coincident_cells(src, vsum, csum, vmax);

  auto fill_face = [&](Index f, const RawFace& rf) {
    face_points(rf, pts, nodes);
    const FaceGeom g = polygon_geometry(pts);
    const Real a = std::sqrt(dot(g.area_vec, g.area_vec));
    if (!(a > 0)) {
      throw MeshError(cell_where(src, rf.owner, cmean[rf.owner]) + " has a face of zero area");
    }
    hg.area(f) = a;
    for (int d = 0; d < 3; ++d) {
      hg.normal(f, d) = g.area_vec[d] / a;
      hg.face_centroid(f, d) = g.centroid[d];
    }
    hg.face_cells(f, 0) = rf.owner;
    hg.face_cells(f, 1) = rf.neigh;
  };
  for (Index f = 0; f < m.n_interior_faces; ++f) fill_face(f, interior[f]);
  for (Index f = m.n_interior_faces; f < nf; ++f) fill_face(f, boundary[f - m.n_interior_faces]);

  hg.upload(m);  // device geometry and, step 4, the CSR cell->face map

  // 5. Closed cells: sum_f sign A n must vanish to round-off.
  const Real closure = max_cell_closure_error(m);
  if (closure > 1e-10) {
    throw MeshError(src.origin + ": a cell is not closed (relative |sum A n| = " + std::to_string(closure) +
                    "); the mesh has gaps or inconsistent faces");
  }
  return m;
}

Real max_cell_closure_error(const Mesh& mesh) {
  auto off = mesh.cell_face_offsets;
  auto cf = mesh.cell_faces;
  auto sg = mesh.cell_face_sign;
  auto area = mesh.face_area;
  auto nrm = mesh.face_normal;
  Real err = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("closure_check"), CellPolicy(0, mesh.n_owned),
      KOKKOS_LAMBDA(const Index c, Real& m) {
        Real s[3] = {0, 0, 0};
        Real asum = 0;
        for (Index k = off(c); k < off(c + 1); ++k) {
          const Index f = cf(k);
          for (int d = 0; d < 3; ++d) s[d] += sg(k) * area(f) * nrm(f, d);
          asum += area(f);
        }
        const Real e = math::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]) / asum;
        if (e > m) m = e;
      },
      Kokkos::Max<Real>(err));
  return err;
}

MeshSource renumber_rcm(const MeshSource& src) {
  const Index nc = src.n_cells();
  // Cell graph through shared nodes is too dense; use shared faces via sorted keys.
  validate_source(src);
  const std::vector<FaceKey> keys = sorted_face_keys(src);
  std::vector<std::vector<Index>> adj(nc);
  for (std::size_t i = 0; i + 1 < keys.size(); ++i)
    if (keys[i].n == keys[i + 1].n) {
      adj[keys[i].cell].push_back(keys[i + 1].cell);
      adj[keys[i + 1].cell].push_back(keys[i].cell);
    }
  std::vector<Index> order;
  order.reserve(nc);
  std::vector<char> seen(nc, 0);
  std::vector<Index> by_degree(nc);
  std::iota(by_degree.begin(), by_degree.end(), 0);
  std::stable_sort(by_degree.begin(), by_degree.end(),
                   [&](Index a, Index b) { return adj[a].size() < adj[b].size(); });
  for (Index start : by_degree) {
    if (seen[start]) continue;
    std::deque<Index> q{start};
    seen[start] = 1;
    while (!q.empty()) {
      const Index c = q.front();
      q.pop_front();
      order.push_back(c);
      std::vector<Index> nb;
      for (Index n : adj[c])
        if (!seen[n]) nb.push_back(n);
      std::stable_sort(nb.begin(), nb.end(), [&](Index a, Index b) { return adj[a].size() < adj[b].size(); });
      for (Index n : nb) {
        if (seen[n]) continue;  // two cells sharing several faces (duplicates) list each other repeatedly
        seen[n] = 1;
        q.push_back(n);
      }
    }
  }
  std::reverse(order.begin(), order.end());
  MeshSource out = src;
  out.shapes.clear();
  out.cell_nodes.clear();
  out.cell_node_offsets.assign(1, 0);
  out.cell_region.clear();
  for (Index c : order) {
    out.shapes.push_back(src.shapes[c]);
    for (Index k = src.cell_node_offsets[c]; k < src.cell_node_offsets[c + 1]; ++k)
      out.cell_nodes.push_back(src.cell_nodes[k]);
    out.cell_node_offsets.push_back(static_cast<Index>(out.cell_nodes.size()));
    if (!src.cell_region.empty()) out.cell_region.push_back(src.cell_region[c]);
  }
  return out;
}

}  // namespace granflow
