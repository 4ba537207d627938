// The read-only mesh Views a kernel needs, bundled so kernels do not depend on core/mesh.hpp.
#pragma once

#include "core/types.hpp"

namespace granflow {

struct MeshViews {
  ConstScalarField cell_volume;
  ConstVecField cell_centroid;
  ConstScalarField face_area;
  ConstVecField face_normal;
  ConstVecField face_centroid;
  ConstFaceCellsView face_cells;
  ConstIndexView cell_face_offsets;
  ConstIndexView cell_faces;
  Kokkos::View<const Real*, Layout, MemSpace> cell_face_sign;
  Index n_owned = 0;
  Index n_local = 0;
  Index n_faces = 0;
  Index n_interior_faces = 0;
};

}  // namespace granflow
