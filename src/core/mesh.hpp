// SPDX-License-Identifier: BSD-3-Clause
// The face-based unstructured finite-volume mesh (src/README.md): device Views for geometry and
// connectivity, the CSR cell->face map with signs, named boundary patches as contiguous face
// ranges, and the host-side node connectivity needed for output.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include "core/types.hpp"
#include "kernels/mesh_views.hpp"

namespace granflow {

enum class CellShape : int { Tet = 4, Pyramid = 5, Prism = 6, Hex = 8 };

inline int shape_nodes(CellShape s) {
  switch (s) {
    case CellShape::Tet: return 4;
    case CellShape::Pyramid: return 5;
    case CellShape::Prism: return 6;
    case CellShape::Hex: return 8;
  }
  return 0;
}

// How a boundary patch behaves in the transport equations. The scene's case decides the kind
// per patch name; generators and the Gmsh reader only name the patches.
enum class BCKind : int { Wall = 0, Symmetry = 1, Inflow = 2, Outflow = 3 };

struct Patch {
  std::string name;
  Index face_begin = 0;  // boundary faces of a patch are contiguous: [face_begin, face_end)
  Index face_end = 0;
  Index size() const { return face_end - face_begin; }
};

// Cells and nodes as produced by a generator or a mesh file, before faces exist.
struct MeshSource {
  std::string origin = "<generated>";  // file name or generator, for error messages
  int dim = 3;                          // 1, 2 or 3: what the mesh represents (all meshes are 3D cells)
  std::vector<std::array<Real, 3>> points;
  std::vector<CellShape> shapes;
  std::vector<Index> cell_node_offsets{0};
  std::vector<Index> cell_nodes;
  std::vector<int> cell_region;  // optional, per cell; empty means region 0 everywhere
  std::vector<std::string> region_names{"bulk"};
  std::vector<std::string> patch_names;
  // Boundary faces given explicitly (Gmsh physical groups): node lists + patch index.
  std::vector<std::vector<Index>> tagged_face_nodes;
  std::vector<int> tagged_face_patch;
  // Otherwise (generators): patch index from the boundary face centroid and outward normal.
  std::function<int(const std::array<Real, 3>& centroid, const std::array<Real, 3>& normal)> classify;

  void add_cell(CellShape s, std::initializer_list<Index> nodes, int region = 0);
  Index n_cells() const { return static_cast<Index>(shapes.size()); }
};

struct Mesh {
  std::string origin;
  int dim = 3;
  Index n_owned = 0;     // cells [0, n_owned) are owned by this rank
  Index n_local = 0;     // [n_owned, n_local) are ghosts refreshed by halo exchange
  Index n_faces = 0;
  Index n_interior_faces = 0;  // faces [0, n_interior_faces) have two cells; the rest are boundary

  ScalarField cell_volume;
  VecField cell_centroid;
  IndexView cell_region;
  ScalarField face_area;
  VecField face_normal;  // unit, owner -> neighbour (outward on boundary faces)
  VecField face_centroid;
  FaceCellsView face_cells;
  IndexView cell_face_offsets;  // CSR, n_local+1
  IndexView cell_faces;
  SignView cell_face_sign;      // +1 if the cell owns the face (flux leaves it), -1 otherwise

  std::vector<Patch> patches;
  std::vector<std::string> region_names;

  // Host copies for output and diagnostics.
  std::vector<std::array<Real, 3>> points;
  std::vector<CellShape> shapes;
  std::vector<Index> cell_node_offsets;
  std::vector<Index> cell_nodes;
  Kokkos::View<Real* [3], Layout, HostMemSpace> cell_centroid_host;
  Kokkos::View<Real*, Layout, HostMemSpace> cell_volume_host;

  MeshViews views() const {
    return MeshViews{cell_volume, cell_centroid, face_area, face_normal, face_centroid, face_cells,
                     cell_face_offsets, cell_faces, cell_face_sign, n_owned, n_local, n_faces, n_interior_faces};
  }
  // The same Views in memory space M: these when M is MemSpace (no copy), otherwise copies made
  // there (per-backend tests on an execution space that cannot reach MemSpace, tests/backends.hpp).
  template <class M>
  MeshViewsIn<M> views_in() const;
  const Patch* find_patch(const std::string& name) const;
  const Patch& patch(const std::string& name) const;  // throws MeshError naming the patches
  Real total_volume() const;
  // Bytes held by the mesh Views on the device (for the memory-per-cell report).
  std::size_t device_bytes() const;
};

template <class M>
MeshViewsIn<M> Mesh::views_in() const {
  if constexpr (std::is_same_v<M, MemSpace>) {
    return views();
  } else {
    auto c = [](const auto& v) { return Kokkos::create_mirror_view_and_copy(M(), v); };
    return MeshViewsIn<M>{c(cell_volume), c(cell_centroid), c(face_area), c(face_normal), c(face_centroid),
                          c(face_cells), c(cell_face_offsets), c(cell_faces), c(cell_face_sign), n_owned, n_local,
                          n_faces, n_interior_faces};
  }
}

// Builds faces (matched by sorted node keys), orientation, geometry, patches and the CSR map.
// Throws MeshError naming the cell for inverted or degenerate cells, open cells, faces shared by
// more than two cells, and boundary faces that no patch claims.
Mesh build_mesh(const MeshSource& src);

// Host-side geometry of a mesh under construction (build_mesh, or a rank's local mesh cut from
// the global one), sized for nf faces and nc cells. upload() allocates the mesh's device Views,
// copies the geometry there, keeps the host copies of cell volume and centroid, and builds the
// CSR cell->face map from face_cells (build_cell_face_map).
struct HostGeometry {
  HostGeometry(Index nf, Index nc);
  Kokkos::View<Real*, Layout, HostMemSpace> area;
  Kokkos::View<Real* [3], Layout, HostMemSpace> normal, face_centroid;
  Kokkos::View<Index* [2], Layout, HostMemSpace> face_cells;
  Kokkos::View<Real*, Layout, HostMemSpace> volume;
  Kokkos::View<Real* [3], Layout, HostMemSpace> cell_centroid;
  Kokkos::View<Index*, Layout, HostMemSpace> region;
  void upload(Mesh& m) const;
};

// The CSR cell->face map of m (m.n_local cells, m.n_faces faces) from m.face_cells, on the device
// without atomics: each cell's faces in ascending face id, sign +1 where it is the face's owner.
void build_cell_face_map(Mesh& m);

// Largest |sum_f sign A n| / sum_f A over all cells (0 for a closed mesh), on the device.
Real max_cell_closure_error(const Mesh& mesh);

// Renumber cells for locality (reverse Cuthill-McKee on the cell graph) before building faces.
MeshSource renumber_rcm(const MeshSource& src);

}  // namespace granflow
