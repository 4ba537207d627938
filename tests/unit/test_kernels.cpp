// SPDX-License-Identifier: BSD-3-Clause
// Kernels on tiny meshes against hand-computed values: limiters, MUSCL face values, gradients,
// face fluxes and the gather update on a 3-cell line.
#include <gtest/gtest.h>

#include <cmath>

#include "backends.hpp"
#include "core/generators.hpp"
#include "kernels/cell_update.hpp"
#include "kernels/face_flux.hpp"
#include "kernels/gradient.hpp"

using namespace granflow;
using kernels::Limiter;

TEST(Kernels, LimiterFunctionsMatchTheirDefinitions) {
  for (Limiter l : {Limiter::Minmod, Limiter::VanLeer, Limiter::Superbee}) {
    EXPECT_DOUBLE_EQ(kernels::limiter_psi(l, 1.0), 1.0);  // second order: psi(1) = 1
    EXPECT_DOUBLE_EQ(kernels::limiter_psi(l, -0.5), 0.0); // extrema: first order
    for (double r = 0; r < 10; r += 0.37) {
      EXPECT_LE(kernels::limiter_psi(l, r), std::min(2.0 * r, 2.0) + 1e-15) << "TVD region";
    }
  }
  EXPECT_DOUBLE_EQ(kernels::limiter_psi(Limiter::Minmod, 3.0), 1.0);
  EXPECT_DOUBLE_EQ(kernels::limiter_psi(Limiter::Minmod, 0.25), 0.25);
  EXPECT_DOUBLE_EQ(kernels::limiter_psi(Limiter::VanLeer, 3.0), 1.5);
  EXPECT_DOUBLE_EQ(kernels::limiter_psi(Limiter::Superbee, 0.25), 0.5);
  EXPECT_DOUBLE_EQ(kernels::limiter_psi(Limiter::Superbee, 1.5), 1.5);
  EXPECT_DOUBLE_EQ(kernels::limiter_psi(Limiter::Superbee, 3.0), 2.0);
  EXPECT_DOUBLE_EQ(kernels::limiter_psi(Limiter::Upwind, 1.0), 0.0);
  // Uniform 1D grid: q_U = 1, q_C = 2, q_D = 4; central gradient (4-1)/2 per cell, d = 1:
  // r = 2*1.5/2 - 1 = 0.5; van Leer psi = 2/3; face = 2 + 0.5*(2/3)*2 = 2.6667.
  EXPECT_NEAR(kernels::muscl_face_value(Limiter::VanLeer, 2.0, 4.0, 1.5), 2.0 + 2.0 / 3.0, 1e-15);
  EXPECT_DOUBLE_EQ(kernels::muscl_face_value(Limiter::Upwind, 2.0, 4.0, 1.5), 2.0);
}

namespace {
Mesh three_cells() { return build_mesh(line_source(3, 0.0, 3.0, 1.0)); }

// The kernels on every execution space of the build (tests/backends.hpp): Kernels.Name<Kokkos::Serial>, ... in ctest
template <class E>
struct Kernels : ::testing::Test {};
TYPED_TEST_SUITE(Kernels, granflow_test::ExecSpaces);
}  // namespace

TYPED_TEST(Kernels, GradientsAreExactForLinearFieldsInTheInterior) {
  using E = TypeParam;
  using M = MemOf<E>;
  const E exec;
  BoxSpec b;
  b.n = {5, 4, 3};
  b.coords[0] = {0.0, 0.1, 0.35, 0.5, 0.8, 1.0};  // non-uniform spacing
  Mesh m = build_mesh(box_source(b));
  CellFieldIn<M> q("q", m.n_local, 1);
  auto h = Kokkos::create_mirror_view(q);
  for (Index c = 0; c < m.n_local; ++c)
    h(c, 0) = 1.0 + 2.0 * m.cell_centroid_host(c, 0) - 3.0 * m.cell_centroid_host(c, 1) + 0.5 * m.cell_centroid_host(c, 2);
  Kokkos::deep_copy(q, h);
  GradFieldIn<M> g("g", m.n_local, 1);
  kernels::least_squares_gradient(exec, m.template views_in<M>(), q, g);
  auto hg = Kokkos::create_mirror_view_and_copy(HostMemSpace(), g);
  int checked = 0;
  for (Index c = 0; c < m.n_owned; ++c) {
    const Real x = m.cell_centroid_host(c, 0), y = m.cell_centroid_host(c, 1), z = m.cell_centroid_host(c, 2);
    const bool interior = x > 0.1 && x < 0.9 && y > 0.25 && y < 0.75 && z > 0.34 && z < 0.66;
    if (!interior) continue;  // boundary faces act as zero-gradient constraints
    EXPECT_NEAR(hg(c, 0, 0), 2.0, 1e-12);
    EXPECT_NEAR(hg(c, 0, 1), -3.0, 1e-12);
    EXPECT_NEAR(hg(c, 0, 2), 0.5, 1e-12);
    ++checked;
  }
  // The interior of the 5 x 4 x 3 box: centroids x 0.225, 0.425, 0.65; y 0.375, 0.625; z 0.5.
  EXPECT_EQ(checked, 3 * 2 * 1);
  // Green–Gauss with distance-weighted face values is exact for linear fields on uniform meshes.
  BoxSpec ub;  // set member by member: GCC 12 fails on the aggregate initialiser inside a template
  ub.n = {4, 4, 4};
  Mesh u = build_mesh(box_source(ub));
  CellFieldIn<M> qu("qu", u.n_local, 1);
  auto hu = Kokkos::create_mirror_view(qu);
  for (Index c = 0; c < u.n_local; ++c) hu(c, 0) = 2.0 * u.cell_centroid_host(c, 0) + u.cell_centroid_host(c, 2);
  Kokkos::deep_copy(qu, hu);
  GradFieldIn<M> gu("gu", u.n_local, 1);
  kernels::green_gauss_gradient(exec, u.template views_in<M>(), qu, gu);
  auto hgu = Kokkos::create_mirror_view_and_copy(HostMemSpace(), gu);
  int checked_u = 0;
  for (Index c = 0; c < u.n_owned; ++c) {
    const Real x = u.cell_centroid_host(c, 0), y = u.cell_centroid_host(c, 1), z = u.cell_centroid_host(c, 2);
    if (x < 0.25 || x > 0.75 || y < 0.25 || y > 0.75 || z < 0.25 || z > 0.75) continue;
    EXPECT_NEAR(hgu(c, 0, 0), 2.0, 1e-12);
    EXPECT_NEAR(hgu(c, 0, 1), 0.0, 1e-12);
    EXPECT_NEAR(hgu(c, 0, 2), 1.0, 1e-12);
    ++checked_u;
  }
  EXPECT_EQ(checked_u, 2 * 2 * 2);  // centroids 0.375 and 0.625 in each direction
}

TYPED_TEST(Kernels, UpwindFluxAndGatherOnThreeCells) {
  using E = TypeParam;
  using M = MemOf<E>;
  const E exec;
  // Cells of unit volume at x = 0.5, 1.5, 2.5 holding 0.1, 0.4, 0.2; U = 0.5 m^3/s to +x on the two
  // interior faces. Upwind fluxes: 0.05 and 0.2. With dt = 0.1 s, gather gives
  // cell0: 0.1 - 0.1*0.05 = 0.095, cell1: 0.4 + 0.1*(0.05 - 0.2) = 0.385, cell2: 0.2 + 0.1*0.2 = 0.22.
  Mesh m = three_cells();
  const MeshViewsIn<M> mv = m.template views_in<M>();
  ASSERT_EQ(m.n_interior_faces, 2);
  CellFieldIn<M> q("q", 3, 1);
  auto hq = Kokkos::create_mirror_view(q);
  for (Index c = 0; c < 3; ++c) {
    const Real x = m.cell_centroid_host(c, 0);
    hq(c, 0) = x < 1 ? 0.1 : (x < 2 ? 0.4 : 0.2);
  }
  Kokkos::deep_copy(q, hq);
  ScalarFieldIn<M> U("U", m.n_faces);
  auto hu = Kokkos::create_mirror_view(U);
  auto n = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_normal);
  for (Index f = 0; f < m.n_faces; ++f) hu(f) = f < m.n_interior_faces ? 0.5 * n(f, 0) : 0.0;
  Kokkos::deep_copy(U, hu);
  FaceFieldIn<M> F("F", m.n_faces, 1);
  kernels::interior_flux(exec, mv, U, q, GradFieldIn<M>(), Limiter::Upwind, F);
  // (the boundary faces' fluxes stay 0: the View is allocated zeroed)
  CellFieldIn<M> out("out", 3, 1);
  kernels::gather_update(exec, mv, q, q, F, FaceFieldIn<M>(), 0.1, 0.0, 1.0, out);
  auto ho = Kokkos::create_mirror_view_and_copy(HostMemSpace(), out);
  for (Index c = 0; c < 3; ++c) {
    const Real x = m.cell_centroid_host(c, 0);
    const Real expect = x < 1 ? 0.095 : (x < 2 ? 0.385 : 0.22);
    EXPECT_NEAR(ho(c, 0), expect, 1e-15) << "cell at x = " << x;
  }
}
