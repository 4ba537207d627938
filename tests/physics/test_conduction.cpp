// SPDX-License-Identifier: BSD-3-Clause
// Implicit face-based conduction (kernels/diffusion.hpp + ImplicitDiffusion): the erfc solution
// of a semi-infinite slab after a surface step (L-infinity bound and second order in space), the
// same on a 2D box, exact series conduction through a two-region wall with a film, the
// discrete energy balance against the boundary heat flow, a discrete manufactured solution on a
// 3D box (both execution spaces the bag uses), and the solver's non-finite and non-converged reports.
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "backends.hpp"
#include "core/error.hpp"
#include "core/generators.hpp"
#include "core/mesh.hpp"
#include "models/caking/implicit_diffusion.hpp"

using namespace granflow;
using namespace granflow::caking;

namespace {

struct Slab {
  Real linf = 0;
  Real energy_error = 0;
};

// alpha = 1 (k = 1, rho c = 1), T0 = 0, T(x=0) = 1 for t > 0, adiabatic far end at x = 1;
// backward Euler with dt = 0.5 h^2 so the O(dt) time error scales like h^2 too.
template <class E>
Slab run_slab(const Mesh& m, Real h, Real t_end) {
  const E exec;
  const Index n = m.n_owned;
  ImplicitDiffusion op(m, "temperature");
  ScalarField k("granflow::test::k", n), cap("granflow::test::cap", n), rhs("granflow::test::rhs", n),
      T("granflow::test::T", n), Told("granflow::test::Told", n), inflow("granflow::test::inflow", n);
  Kokkos::deep_copy(k, 1.0);
  op.set_diffusivity(exec, k);
  op.set_fixed_value(exec, m.patch("xmin"), 1.0);
  const int steps = static_cast<int>(std::ceil(t_end / (0.5 * h * h)));
  const Real dt = t_end / steps;
  auto vol = m.cell_volume;
  Kokkos::parallel_for(
      "granflow::test::cap", Kokkos::RangePolicy<E>(exec, 0, n), KOKKOS_LAMBDA(Index i) { cap(i) = vol(i) / dt; });
  Real heat_in = 0;
  for (int s = 0; s < steps; ++s) {
    Kokkos::deep_copy(Told, T);
    Kokkos::parallel_for(
        "granflow::test::rhs", Kokkos::RangePolicy<E>(exec, 0, n), KOKKOS_LAMBDA(Index i) { rhs(i) = cap(i) * Told(i); });
    op.solve(exec, cap, rhs, T);
    heat_in += dt * op.boundary_inflow(exec, T);
  }
  Slab r;
  auto Th = Kokkos::create_mirror_view_and_copy(HostMemSpace(), T);
  Real energy = 0;
  for (Index i = 0; i < n; ++i) {
    const Real x = m.cell_centroid_host(i, 0);
    const Real exact = std::erfc(x / (2.0 * std::sqrt(t_end)));
    r.linf = std::max(r.linf, std::fabs(Th(i) - exact));
    energy += Th(i) * m.cell_volume_host(i);
  }
  r.energy_error = std::fabs(energy - heat_in) / heat_in;
  return r;
}

// value_in where cell_region == region, value_out elsewhere. Not inline in a TEST: nvcc rejects
// device lambdas in gtest's private TestBody.
template <class E>
void fill_by_region(const Mesh& m, int region, Real value_in, Real value_out, const ScalarField& f) {
  auto reg = m.cell_region;
  Kokkos::parallel_for(
      "granflow::test::fill_by_region", Kokkos::RangePolicy<E>(0, m.n_owned),
      KOKKOS_LAMBDA(Index i) { f(i) = reg(i) == region ? value_in : value_out; });
}

// The solver on every execution space of the build that reaches the default memory space (the
// operator's Views are typed on MemSpace; tests/backends.hpp): Conduction.Name<Kokkos::Serial>, ...
template <class E>
struct Conduction : ::testing::Test {};
TYPED_TEST_SUITE(Conduction, granflow_test::ExecSpacesOnDefaultMemory);
}  // namespace

// L-infinity error at t = 0.01 (penetration 2 sqrt(t) = 0.2, the far end at x = 1 sees
// erfc(5) ~ 1.5e-12). Bound: 2e-3 at h = 0.01, a factor 2 above the measured 1.01e-3 (errors
// 1.63e-2, 4.07e-3, 1.01e-3, 2.53e-4 for n = 25..200: order 2.0); a first-order boundary
// treatment (e.g. the half-cell distance taken as h) gives errors of ~1e-2 at h = 0.01.
// The energy balance here uses the solved field directly, so it closes to the CG tolerance.
TYPED_TEST(Conduction, ErfcSemiInfiniteSlabSecondOrder) {
  using E = TypeParam;
  const Real t_end = 0.01;
  std::vector<Real> err;
  for (Index n : {25, 50, 100, 200}) {
    const Mesh m = build_mesh(line_source(n, 0.0, 1.0, 1.0));
    const Slab s = run_slab<E>(m, 1.0 / n, t_end);
    err.push_back(s.linf);
    std::printf("erfc slab: n = %d  Linf = %.4e  energy balance = %.2e\n", n, s.linf, s.energy_error);
    EXPECT_LT(s.energy_error, 1e-9) << "energy balance vs boundary heat flow, n = " << n;
  }
  EXPECT_LT(err[2], 2e-3);
  for (std::size_t k = 1; k < err.size(); ++k) {
    const Real order = std::log2(err[k - 1] / err[k]);
    EXPECT_GT(order, 1.8) << "observed order between refinements " << k - 1 << " and " << k << ": errors "
                          << err[k - 1] << " -> " << err[k];
  }
}

// The same solution on a 2D box (cells 100 x 4) with the step on xmin: the face-based operator
// must give the 1D answer (the y faces carry no flux) with the same error as the line.
TYPED_TEST(Conduction, ErfcOnBoxMeshMatchesLine) {
  using E = TypeParam;
  BoxSpec b;
  b.n = {100, 4, 1};
  b.hi = {1.0, 0.2, 0.05};
  const Mesh box = build_mesh(box_source(b));
  const Mesh line = build_mesh(line_source(100, 0.0, 1.0, 1.0));
  const Slab sb = run_slab<E>(box, 0.01, 0.01);
  const Slab sl = run_slab<E>(line, 0.01, 0.01);
  EXPECT_LT(sb.linf, 2e-3);
  EXPECT_NEAR(sb.linf, sl.linf, 1e-9);
  EXPECT_LT(sb.energy_error, 1e-9);
}

// Steady conduction through a 5 mm LDPE layer (k = 0.33) and 95 mm of bed (k = 0.13) with a film
// (h = 10) outside at 40 C and 18 C fixed inside: the series resistances give the exact flux
// q = 22 / (1/10 + 0.005/0.33 + 0.095/0.13) and a piecewise-linear profile, which the two-point
// flux with the series face mean reproduces to round-off on any mesh aligned with the interface.
TYPED_TEST(Conduction, SeriesWallWithFilmIsExact) {
  using E = TypeParam;
  const E exec;
  MeshSource src = line_source(40, 0.0, 0.1, 1.0);  // 2.5 mm cells: the interface at 5 mm is a face
  src.region_names = {"bulk", "wall"};
  src.cell_region.assign(40, 0);
  for (int i = 0; i < 40; ++i)
    if ((i + 0.5) * 0.1 / 40 < 0.005) src.cell_region[i] = 1;
  const Mesh m = build_mesh(src);
  const Index n = m.n_owned;
  ScalarField k("granflow::test::k", n), cap("granflow::test::cap", n), rhs("granflow::test::rhs", n),
      T("granflow::test::T", n);
  fill_by_region<E>(m, 1, 0.33, 0.13, k);
  ImplicitDiffusion op(m, "temperature", SolverSettings{1e-14, 10000});
  op.set_diffusivity(exec, k);
  op.set_film(exec, m.patch("xmin"), 10.0, 40.0);
  op.set_fixed_value(exec, m.patch("xmax"), 18.0);
  Kokkos::deep_copy(cap, 0.0);  // steady state: no capacity
  Kokkos::deep_copy(rhs, 0.0);
  const SolveStats st = op.solve(exec, cap, rhs, T);
  EXPECT_GT(st.iterations, 0);
  const Real q = 22.0 / (1.0 / 10 + 0.005 / 0.33 + 0.095 / 0.13);
  EXPECT_NEAR(op.boundary_inflow(m.patch("xmin"), T), q, 1e-10 * q);
  EXPECT_NEAR(op.boundary_inflow(m.patch("xmax"), T), -q, 1e-10 * q);
  auto Th = Kokkos::create_mirror_view_and_copy(HostMemSpace(), T);
  const Real ts = 40.0 - q / 10.0;  // outer surface
  for (Index i = 0; i < n; ++i) {
    const Real x = m.cell_centroid_host(i, 0);
    const Real exact = x < 0.005 ? ts - q * x / 0.33 : ts - q * 0.005 / 0.33 - q * (x - 0.005) / 0.13;
    EXPECT_NEAR(Th(i), exact, 1e-9) << "cell " << i;
  }
}

TYPED_TEST(Conduction, NonConvergedSolveThrowsWithResidualAndIterations) {
  using E = TypeParam;
  const E exec;
  const Mesh m = build_mesh(line_source(200, 0.0, 1.0, 1.0));
  const Index n = m.n_owned;
  ScalarField k("granflow::test::k", n), cap("granflow::test::cap", n), rhs("granflow::test::rhs", n),
      T("granflow::test::T", n);
  Kokkos::deep_copy(k, 1.0);
  Kokkos::deep_copy(cap, 1e-6);
  Kokkos::deep_copy(rhs, 0.0);
  ImplicitDiffusion op(m, "temperature", SolverSettings{1e-12, 3});
  op.set_diffusivity(exec, k);
  op.set_fixed_value(exec, m.patch("xmin"), 1.0);
  try {
    op.solve(exec, cap, rhs, T);
    FAIL() << "expected NumericalError";
  } catch (const NumericalError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("temperature"), std::string::npos) << w;
    EXPECT_NE(w.find("residual"), std::string::npos) << w;
    EXPECT_NE(w.find("after 3 CG iterations"), std::string::npos) << w;
  }
}

namespace {

// Discrete manufactured solution: for a chosen u*, base_rhs = capacity u* - net_inflow(u*) makes
// u* the exact solution of the assembled system (implicit_diffusion.hpp: the row of cell i is
// capacity_i u_i - net inflow_i = base_rhs_i). A 3D box with a diffusivity varying over two
// decades, film, fixed-value and zero-flux patches; returns max |u - u*| / max |u*| and the stats.
struct Manufactured {
  Real rel_error = 0;
  SolveStats stats;
};

template <class Exec>
Manufactured run_manufactured(const Exec& exec, Real capacity, Real tolerance) {
  BoxSpec b;
  b.n = {12, 10, 8};
  b.hi = {1.2, 1.0, 0.8};
  const Mesh m = build_mesh(box_source(b));
  const Index n = m.n_owned;
  ScalarField k("granflow::test::k", n), cap("granflow::test::cap", n), rhs("granflow::test::rhs", n),
      u("granflow::test::u", n), ustar("granflow::test::ustar", n), inflow("granflow::test::inflow", n);
  auto x = m.cell_centroid;
  Kokkos::parallel_for(
      "granflow::test::manufactured", CellPolicy(0, n), KOKKOS_LAMBDA(Index i) {
        const Real px = x(i, 0), py = x(i, 1), pz = x(i, 2);
        k(i) = 0.1 + 10.0 * px * px * (1.0 + py);                                  // 0.1 .. ~30
        ustar(i) = 300.0 + 5.0 * math::sin(3.0 * px) * math::cos(2.0 * py) + pz;  // K
        cap(i) = capacity;
      });
  ImplicitDiffusion op(m, "temperature", SolverSettings{tolerance, 10000});
  op.set_diffusivity(exec, k);
  op.set_film(exec, m.patch("xmin"), 10.0, 313.15);
  op.set_fixed_value(exec, m.patch("xmax"), 291.15);
  op.set_fixed_value(exec, m.patch("ymin"), 283.15);
  op.set_zero_flux(exec, m.patch("ymax"));
  op.set_zero_flux(exec, m.patch("zmin"));
  op.set_film(exec, m.patch("zmax"), 3.0, 300.0);
  op.net_inflow(exec, ustar, inflow);
  Kokkos::parallel_for(
      "granflow::test::manufactured_rhs", Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(Index i) { rhs(i) = cap(i) * ustar(i) - inflow(i); });
  Kokkos::deep_copy(exec, u, 290.0);  // initial guess far from u*
  Manufactured r;
  r.stats = op.solve(exec, cap, rhs, u);
  auto uh = Kokkos::create_mirror_view_and_copy(HostMemSpace(), u);
  auto sh = Kokkos::create_mirror_view_and_copy(HostMemSpace(), ustar);
  Real err = 0, mag = 0;
  for (Index i = 0; i < n; ++i) {
    err = std::max(err, std::fabs(uh(i) - sh(i)));
    mag = std::max(mag, std::fabs(sh(i)));
  }
  r.rel_error = err / mag;
  return r;
}

}  // namespace

// Steady (no capacity: the worst-conditioned system the bag sees) and transient (capacity
// rho c V / dt ~ 1e3 times the conductances) on the default execution space and on the bag's
// small-mesh space (core/types.hpp; the same as the default one in a Serial build). Measured
// (Serial, Kokkos Kernels 3.4): errors 3.7e-15 steady (85 CG iterations), 7.4e-16 transient (6).
TEST(Conduction, ManufacturedSolutionOn3DBox) {
  for (const Real capacity : {0.0, 1e3}) {
    const Manufactured d = run_manufactured(ExecSpace(), capacity, 1e-14);
    const Manufactured s = run_manufactured(SmallExecSpace(), capacity, 1e-14);
    std::printf("manufactured 3D box, capacity %g: error %.2e (%d CG iterations), small-mesh space %.2e (%d)\n",
                capacity, d.rel_error, d.stats.iterations, s.rel_error, s.stats.iterations);
    EXPECT_LT(d.rel_error, 1e-11) << "capacity " << capacity;
    EXPECT_LT(s.rel_error, 1e-11) << "capacity " << capacity;
    EXPECT_LT(d.stats.relative_residual, 1e-13);  // 1e-14, or the round-off floor 1e-15 ||b|| / ||r0||
    EXPECT_GT(d.stats.iterations, 0);
    // CG's convergence rate: 85 and 6 iterations measured; without the conjugate directions
    // (p = z, preconditioned steepest descent) the steady case needs ~1600.
    EXPECT_LT(d.stats.iterations, capacity > 0 ? 20 : 200) << "capacity " << capacity;
  }
  // A looser tolerance must still converge, in fewer iterations.
  const Manufactured loose = run_manufactured(ExecSpace(), 0.0, 1e-6);
  const Manufactured tight = run_manufactured(ExecSpace(), 0.0, 1e-14);
  EXPECT_LT(loose.stats.iterations, tight.stats.iterations);
  EXPECT_LT(loose.rel_error, 1e-3);
}

// Non-finite values are reported with the cell: in the right-hand side, and in the initial guess
// (the right-hand side finite, so the first residual is not).
TEST(Conduction, NonFiniteValuesNameTheCell) {
  const Mesh m = build_mesh(line_source(20, 0.0, 1.0, 1.0));
  const Index n = m.n_owned;
  ScalarField k("granflow::test::k", n), cap("granflow::test::cap", n), rhs("granflow::test::rhs", n),
      T("granflow::test::T", n);
  Kokkos::deep_copy(k, 1.0);
  Kokkos::deep_copy(cap, 1.0);
  Kokkos::deep_copy(rhs, 1.0);
  Kokkos::deep_copy(T, 1.0);
  ImplicitDiffusion op(m, "temperature");
  op.set_diffusivity(k);
  op.set_fixed_value(m.patch("xmin"), 1.0);
  Kokkos::deep_copy(Kokkos::subview(rhs, 7), std::nan(""));
  try {
    op.solve(cap, rhs, T);
    FAIL() << "expected NumericalError";
  } catch (const NumericalError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("right-hand side is not finite in cell 7 at (0.375"), std::string::npos) << w;
  }
  Kokkos::deep_copy(rhs, 1.0);
  Kokkos::deep_copy(Kokkos::subview(T, 12), std::nan(""));
  try {
    op.solve(cap, rhs, T);
    FAIL() << "expected NumericalError";
  } catch (const NumericalError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("temperature"), std::string::npos) << w;
    EXPECT_NE(w.find("not finite in cell 12 at (0.625"), std::string::npos) << w;
  }
}
