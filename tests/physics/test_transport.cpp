// SPDX-License-Identifier: BSD-3-Clause
// Transport physics: uniform fields, conservation with in/outflow, bounds at CFL 0.99, measured
// order of accuracy (fraction and composition reconstruction), and solid-body rotation of a blob.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <utility>
#include <random>

#include "core/generators.hpp"
#include "backends.hpp"
#include "models/transport/transport.hpp"

// A named namespace: the suite Transport below hides granflow::Transport inside it.
namespace transport_tests {
using namespace granflow;

namespace {

using HostCell = Kokkos::View<Real**, ClassLayout, HostMemSpace>;

std::vector<PatchBC> all_walls(const Mesh& m) { return std::vector<PatchBC>(m.patches.size()); }

void set_bc(std::vector<PatchBC>& b, const Mesh& m, const std::string& name, BCKind k, std::vector<Real> fr = {}) {
  const Patch* p = m.find_patch(name);
  ASSERT_NE(p, nullptr);
  b[p - m.patches.data()] = PatchBC{k, fr};
}

// U = u(x_f).n A for a velocity field given on the host, in memory space M.
template <class M, class F>
ScalarFieldIn<M> face_flux(const Mesh& m, F u) {
  ScalarFieldIn<M> U("U", m.n_faces);
  auto h = Kokkos::create_mirror_view(U);
  auto xf = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_centroid);
  auto n = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_normal);
  auto a = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_area);
  for (Index f = 0; f < m.n_faces; ++f) {
    const auto v = u(xf(f, 0), xf(f, 1), xf(f, 2));
    h(f) = a(f) * (v[0] * n(f, 0) + v[1] * n(f, 1) + v[2] * n(f, 2));
  }
  Kokkos::deep_copy(U, h);
  return U;
}

template <class M, class F>
CellFieldIn<M> cell_field(const Mesh& m, int nk, F init) {
  CellFieldIn<M> q("q", m.n_local, nk);
  auto h = Kokkos::create_mirror_view(q);
  for (Index c = 0; c < m.n_local; ++c)
    for (int k = 0; k < nk; ++k) h(c, k) = init(m.cell_centroid_host(c, 0), m.cell_centroid_host(c, 1), k);
  Kokkos::deep_copy(q, h);
  return q;
}

Mesh square(Index n) {
  BoxSpec b;
  b.n = {n, n, 1};
  b.hi = {1.0, 1.0, 1.0 / n};
  return build_mesh(box_source(b));
}

TransportOptions opts(kernels::Limiter l, int rk, Real cfl) {
  TransportOptions o;
  o.limiter = l;
  o.rk_order = rk;
  o.cfl = cfl;
  o.phi_max = 0.64;
  return o;
}

auto rotation = [](Real x, Real y, Real) { return std::array<Real, 3>{-2 * M_PI * (y - 0.5), 2 * M_PI * (x - 0.5), 0}; };

// Face fluxes of a cellular vortex from its streamfunction psi = sin(pi x) sin(pi y) / pi on a
// uniform n x n box of thickness 1/n: U = difference of psi between the face's end points, so the
// field is discretely divergence-free and has no flux through the walls.
template <class M>
ScalarFieldIn<M> vortex_flux(const Mesh& m, Index n) {
  auto psi = [](Real x, Real y) { return std::sin(M_PI * x) * std::sin(M_PI * y) / M_PI; };
  const Real h = 1.0 / n;
  ScalarFieldIn<M> U("U", m.n_faces);
  auto hu = Kokkos::create_mirror_view(U);
  auto xf = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_centroid);
  auto nn = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_normal);
  for (Index f = 0; f < m.n_faces; ++f) {
    const Real x = xf(f, 0), y = xf(f, 1);
    if (std::fabs(nn(f, 0)) > 0.5)
      hu(f) = nn(f, 0) * (psi(x, y + h / 2) - psi(x, y - h / 2)) * h;
    else if (std::fabs(nn(f, 1)) > 0.5)
      hu(f) = -nn(f, 1) * (psi(x + h / 2, y) - psi(x - h / 2, y)) * h;
    else
      hu(f) = 0;
  }
  Kokkos::deep_copy(U, hu);
  return U;
}

// One suite per execution space of the build (tests/backends.hpp): Transport.Name<Kokkos::Serial>, ...
template <class E>
struct Transport : ::testing::Test {};
TYPED_TEST_SUITE(Transport, granflow_test::ExecSpaces);

}  // namespace

TYPED_TEST(Transport, UniformFieldStaysUniformInDivergenceFreeFlow) {
  using E = TypeParam;
  using M = MemOf<E>;
  Mesh m = square(24);
  for (auto lim : {kernels::Limiter::Upwind, kernels::Limiter::VanLeer, kernels::Limiter::Superbee}) {
    TransportT<E> tr(m, 2, opts(lim, 3, 0.9), all_walls(m), false);
    CellFieldIn<M> q = cell_field<M>(m, 2, [](Real, Real, int k) { return k == 0 ? 0.3 : 0.2; });
    ScalarFieldIn<M> U = vortex_flux<M>(m, 24);
    const Real dt = tr.stable_dt(U);
    for (int s = 0; s < 200; ++s) tr.step(q, U, dt);
    auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
    Real err = 0;
    for (Index c = 0; c < m.n_owned; ++c) err = std::max({err, std::fabs(h(c, 0) - 0.3), std::fabs(h(c, 1) - 0.2)});
    EXPECT_LT(err, 1e-13) << "limiter " << static_cast<int>(lim);
  }
}

TYPED_TEST(Transport, ConservesEveryClassWithInflowAndOutflowOver1000Steps) {
  using E = TypeParam;
  using M = MemOf<E>;
  Mesh m = square(20);
  auto bcs = all_walls(m);
  set_bc(bcs, m, "xmin", BCKind::Inflow, {0.1, 0.4, 0.0});
  set_bc(bcs, m, "ymin", BCKind::Inflow, {0.5, 0.0, 0.1});
  set_bc(bcs, m, "xmax", BCKind::Outflow);
  set_bc(bcs, m, "ymax", BCKind::Outflow);
  TransportT<E> tr(m, 3, opts(kernels::Limiter::VanLeer, 2, 0.9), bcs, false);
  CellFieldIn<M> q = cell_field<M>(m, 3, [](Real x, Real y, int k) {
    return (x < 0.5) == (y < 0.4) ? (k == 0 ? 0.3 : 0.1) : (k == 2 ? 0.6 : 0.0);
  });
  ScalarFieldIn<M> U = face_flux<M>(m, [](Real, Real, Real) { return std::array<Real, 3>{0.7, 0.4, 0}; });
  const auto v0 = tr.class_volumes(q);
  const Real dt = tr.stable_dt(U);
  for (int s = 0; s < 1000; ++s) tr.step(q, U, dt);
  const auto v1 = tr.class_volumes(q);
  for (int k = 0; k < 3; ++k) {
    Real out = 0;
    for (const auto& p : tr.boundary_outflow()) out += p[k];
    // Relative to the domain volume (1.0 here): the budget must close to round-off.
    EXPECT_LT(std::fabs(v1[k] - v0[k] + out), 1e-12) << "class " << k;
  }
  // The inflow composition has replaced the initial field (1000 steps carry material well past the domain).
  EXPECT_GT(std::fabs(v1[0] - v0[0]), 1e-3);
}

TYPED_TEST(Transport, BoundsHoldAtCfl099WithDiscontinuousAndConvergingFlow) {
  using E = TypeParam;
  using M = MemOf<E>;
  Mesh m = square(32);
  for (auto lim : {kernels::Limiter::Upwind, kernels::Limiter::Minmod, kernels::Limiter::VanLeer, kernels::Limiter::Superbee})
    for (int rk : {1, 2, 3}) {
      TransportT<E> tr(m, 2, opts(lim, rk, 0.99), all_walls(m), false);
      // A full (phi_max) block next to empty cells, pushed into a wall by a converging flow:
      // without the packing limiter the cells at the wall would overfill.
      CellFieldIn<M> q = cell_field<M>(m, 2, [](Real x, Real y, int k) {
        return (x > 0.3 && x < 0.7 && y > 0.2 && y < 0.8) ? (k == 0 ? 0.64 : 0.0) : (k == 1 ? 0.1 : 0.0);
      });
      ScalarFieldIn<M> U = face_flux<M>(m, [](Real x, Real y, Real) { return std::array<Real, 3>{1.0, 0.5 * std::sin(6 * y), 0}; });
      const Real dt = tr.stable_dt(U);
      const auto v_init = tr.class_volumes(q);
      ASSERT_NO_THROW(for (int s = 0; s < 150; ++s) tr.step(q, U, dt)) << "limiter " << static_cast<int>(lim) << " rk " << rk;
      auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
      Real mn = 1, mx = 0;
      for (Index c = 0; c < m.n_owned; ++c) {
        mn = std::min({mn, h(c, 0), h(c, 1)});
        mx = std::max(mx, h(c, 0) + h(c, 1));
      }
      EXPECT_GE(mn, -1e-14);
      EXPECT_LE(mx, 0.64 + 1e-12) << "limiter " << static_cast<int>(lim) << " rk " << rk;
      EXPECT_GT(mx, 0.64 - 1e-6) << "material really piled up against the wall";
      // Walls everywhere: no class gains or loses volume (limiting only redistributes fluxes).
      const auto v = tr.class_volumes(q);
      for (int k = 0; k < 2; ++k) EXPECT_NEAR(v[k], v_init[k], 1e-12 * (v_init[0] + v_init[1]));
      tr.check(q, 0.0, "f");
    }
}

namespace {
// Equal steps at most the transport's stable one up to time T.
template <class TR, class Q, class V>
void run_to(TR& tr, const Q& q, const V& U, Real T) {
  Real dt = tr.stable_dt(U);
  const int steps = static_cast<int>(std::ceil(T / dt));
  dt = T / steps;
  for (int s = 0; s < steps; ++s) tr.step(q, U, dt);
}

// L1 error on x in [0.4, 1] of a smooth monotone profile advected at u = 1 to t = 0.3.
template <class E>
Real advect_profile_error(Index n, kernels::Limiter lim, int rk) {
  using M = MemOf<E>;
  Mesh m = build_mesh(line_source(n, 0.0, 1.0, 1.0));
  auto bcs = all_walls(m);
  auto prof = [](Real x) { return 0.3 + 0.1 * std::tanh((x - 0.35) / 0.08); };
  set_bc(bcs, m, "xmin", BCKind::Inflow, {prof(-1e9)});
  set_bc(bcs, m, "xmax", BCKind::Outflow);
  TransportT<E> tr(m, 1, opts(lim, rk, 0.5), bcs, false);
  CellFieldIn<M> q = cell_field<M>(m, 1, [&](Real x, Real, int) {
    // Cell average of the profile (5-point Gauss would be overkill: Simpson on the cell).
    const Real h = 1.0 / n;
    return (prof(x - h / 2) + 4 * prof(x) + prof(x + h / 2)) / 6;
  });
  ScalarFieldIn<M> U = face_flux<M>(m, [](Real, Real, Real) { return std::array<Real, 3>{1.0, 0, 0}; });
  const Real T = 0.3;
  run_to(tr, q, U, T);
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
  Real err = 0;
  for (Index c = 0; c < m.n_owned; ++c) {
    const Real x = m.cell_centroid_host(c, 0);
    if (x < 0.4) continue;
    const Real hh = 1.0 / n;
    const Real exact = (prof(x - T - hh / 2) + 4 * prof(x - T) + prof(x - T + hh / 2)) / 6;
    err += std::fabs(h(c, 0) - exact) * hh;
  }
  return err;
}
}  // namespace

TYPED_TEST(Transport, MeasuredOrderOfAccuracy) {
  using E = TypeParam;
  struct Case {
    kernels::Limiter lim;
    int rk;
    Real min_order, max_order;
  };
  // Upwind is first order; MUSCL with a TVD limiter is second order on smooth monotone profiles.
  for (const Case& c : {Case{kernels::Limiter::Upwind, 1, 0.85, 1.15}, Case{kernels::Limiter::VanLeer, 2, 1.8, 2.6},
                        Case{kernels::Limiter::Minmod, 2, 1.8, 2.6}, Case{kernels::Limiter::Superbee, 3, 1.8, 3.0}}) {
    const Real e1 = advect_profile_error<E>(100, c.lim, c.rk);
    const Real e2 = advect_profile_error<E>(200, c.lim, c.rk);
    const Real e3 = advect_profile_error<E>(400, c.lim, c.rk);
    const Real p = std::log2(e2 / e3);
    this->RecordProperty("order_" + std::to_string(static_cast<int>(c.lim)), std::to_string(p));
    std::printf("limiter %d rk %d: L1 errors %.3e %.3e %.3e, orders %.3f %.3f\n", static_cast<int>(c.lim), c.rk, e1, e2,
                e3, std::log2(e1 / e2), p);
    EXPECT_GE(p, c.min_order);
    EXPECT_LE(p, c.max_order);
  }
}

namespace {
// Two classes at phi = 0.6 with the smooth profile as class 0 (composition reconstruction): the L1
// error of class 0 and the largest deviation of phi from 0.6 after the run.
template <class E>
std::pair<Real, Real> advect_composition_error(Index n, int rk) {
  using M = MemOf<E>;
  Mesh m = build_mesh(line_source(n, 0.0, 1.0, 1.0));
  auto bcs = all_walls(m);
  auto prof = [](Real x) { return 0.3 + 0.1 * std::tanh((x - 0.35) / 0.08); };
  set_bc(bcs, m, "xmin", BCKind::Inflow, {prof(-1e9), 0.6 - prof(-1e9)});
  set_bc(bcs, m, "xmax", BCKind::Outflow);
  TransportOptions o = opts(kernels::Limiter::VanLeer, rk, 0.5);
  o.composition = true;
  TransportT<E> tr(m, 2, o, bcs, false);
  const Real h = 1.0 / n;
  auto avg = [&](Real x) { return (prof(x - h / 2) + 4 * prof(x) + prof(x + h / 2)) / 6; };
  CellFieldIn<M> q = cell_field<M>(m, 2, [&](Real x, Real, int k) { return k == 0 ? avg(x) : 0.6 - avg(x); });
  ScalarFieldIn<M> U = face_flux<M>(m, [](Real, Real, Real) { return std::array<Real, 3>{1.0, 0, 0}; });
  const Real T = 0.3;
  run_to(tr, q, U, T);
  auto hq = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
  Real err = 0, dphi = 0;
  for (Index c = 0; c < m.n_owned; ++c) {
    const Real x = m.cell_centroid_host(c, 0);
    dphi = std::max(dphi, std::fabs(hq(c, 0) + hq(c, 1) - 0.6));
    if (x >= 0.4) err += std::fabs(hq(c, 0) - avg(x - T)) * h;
  }
  return {err, dphi};
}
}  // namespace

// Composition reconstruction (the bin's MUSCL): second order in the composition, while the solids
// flux is the upwind one, so a uniform phi stays uniform to round-off, and on a random state one
// step moves phi exactly as upwind does (to round-off) with every class non-negative.
TYPED_TEST(Transport, CompositionReconstructionIsSecondOrderAndKeepsThePhiOfUpwind) {
  using E = TypeParam;
  using M = MemOf<E>;
  const auto r1 = advect_composition_error<E>(100, 2), r2 = advect_composition_error<E>(200, 2),
             r3 = advect_composition_error<E>(400, 2);
  std::printf("composition MUSCL (van Leer, RK2): L1 %.3e %.3e %.3e, orders %.3f %.3f; phi deviation %.2e\n", r1.first,
              r2.first, r3.first, std::log2(r1.first / r2.first), std::log2(r2.first / r3.first), r3.second);
  EXPECT_GE(std::log2(r2.first / r3.first), 1.8);
  for (const auto& r : {r1, r2, r3}) EXPECT_LT(r.second, 1e-13);
  // Random state on a 2D box, random divergence-carrying flux: phi after one composition-MUSCL
  // step equals phi after one upwind step.
  BoxSpec b;
  b.n = {12, 9, 1};
  Mesh m = build_mesh(box_source(b));
  std::mt19937 rng(11);
  std::uniform_real_distribution<Real> u01(0.0, 1.0);
  CellFieldIn<M> qa("qa", m.n_local, 3), qb("qb", m.n_local, 3);
  auto h = Kokkos::create_mirror_view(qa);
  for (Index c = 0; c < m.n_local; ++c) {
    const Real phi = 0.6 * u01(rng);
    Real w[3] = {u01(rng), u01(rng) * u01(rng), u01(rng)}, sw = w[0] + w[1] + w[2];
    for (int k = 0; k < 3; ++k) h(c, k) = phi * w[k] / sw;
  }
  Kokkos::deep_copy(qa, h);
  Kokkos::deep_copy(qb, h);
  ScalarFieldIn<M> U("U", m.n_faces);
  auto hu = Kokkos::create_mirror_view(U);
  for (Index f = 0; f < m.n_interior_faces; ++f) hu(f) = 0.02 * (u01(rng) - 0.5);
  Kokkos::deep_copy(U, hu);
  TransportOptions oc = opts(kernels::Limiter::VanLeer, 1, 0.5), ou = opts(kernels::Limiter::Upwind, 1, 0.5);
  oc.composition = true;
  oc.phi_max = ou.phi_max = 0.9999;  // the random fluxes may overfill: keep the packing limiter out of it
  TransportT<E> tc(m, 3, oc, all_walls(m), false), tu(m, 3, ou, all_walls(m), false);
  const Real dt = 0.5 * std::min(tc.stable_dt(U), tu.stable_dt(U));
  tc.step(qa, U, dt);
  tu.step(qb, U, dt);
  auto ha = Kokkos::create_mirror_view_and_copy(HostMemSpace(), qa);
  auto hb = Kokkos::create_mirror_view_and_copy(HostMemSpace(), qb);
  Real worst = 0, differs = 0;
  for (Index c = 0; c < m.n_owned; ++c) {
    worst = std::max(worst, std::fabs((ha(c, 0) + ha(c, 1) + ha(c, 2)) - (hb(c, 0) + hb(c, 1) + hb(c, 2))));
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(ha(c, k), 0.0);
      differs = std::max(differs, std::fabs(ha(c, k) - hb(c, k)));
    }
  }
  EXPECT_LT(worst, 1e-14);
  EXPECT_GT(differs, 1e-6);  // the composition did move differently: the reconstruction acted
}

TYPED_TEST(Transport, SolidBodyRotationReturnsTheBlob) {
  using E = TypeParam;
  using M = MemOf<E>;
  // Cosine bell of radius 0.15 at (0.5, 0.75), one revolution. Documented bounds (tests/README.md):
  // relative L1 error < 0.26 at 64^2 and < 0.09 at 128^2 with MUSCL/van Leer/SSP-RK2, CFL 0.8
  // (measured 0.236 and 0.073: the bell spans only ~10 and ~19 cells across).
  auto bell = [](Real x, Real y, int) {
    const Real r = std::sqrt((x - 0.5) * (x - 0.5) + (y - 0.75) * (y - 0.75));
    return r < 0.15 ? 0.3 * (1 + std::cos(M_PI * r / 0.15)) : 0.0;
  };
  std::vector<Real> errs;
  for (Index n : {64, 128}) {
    Mesh m = square(n);
    TransportT<E> tr(m, 1, opts(kernels::Limiter::VanLeer, 2, 0.8), all_walls(m), false);
    CellFieldIn<M> q = cell_field<M>(m, 1, bell);
    CellFieldIn<M> q0 = cell_field<M>(m, 1, bell);
    ScalarFieldIn<M> U = face_flux<M>(m, rotation);
    Real dt = tr.stable_dt(U);
    const int steps = static_cast<int>(std::ceil(1.0 / dt));
    dt = 1.0 / steps;
    for (int s = 0; s < steps; ++s) tr.step(q, U, dt);
    auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
    auto h0 = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q0);
    Real e = 0, ref = 0;
    for (Index c = 0; c < m.n_owned; ++c) {
      e += std::fabs(h(c, 0) - h0(c, 0));
      ref += h0(c, 0);
    }
    errs.push_back(e / ref);
    std::printf("rotation %dx%d: relative L1 error %.4f\n", n, n, e / ref);
  }
  EXPECT_LT(errs[0], 0.26);
  EXPECT_LT(errs[1], 0.09);
  EXPECT_GT(errs[0] / errs[1], 2.5) << "error must fall at better than first order with resolution";
}

// The fused stage (kernels/fused_stage.hpp) against the general path (flux, limiter, gather):
// bitwise the same fractions, boundary outflows and limited-stage counts, for both
// reconstructions, every RK order, with and without an exchange flux, in a flow that piles
// material against a wall (so the limiter acts in some stages and the fused pass hands them over).
namespace {
template <class E>
struct FusedRun {
  std::vector<Real> q;
  std::vector<double> outflow;
  long limited = 0, fused = 0, fallbacks = 0;
};

template <class E>
FusedRun<E> fused_run(const Mesh& m, kernels::Limiter lim, int rk, bool composition, bool exchange, bool fused) {
  using M = MemOf<E>;
  auto bcs = all_walls(m);
  set_bc(bcs, m, "xmin", BCKind::Inflow, {0.2, 0.3});
  set_bc(bcs, m, "ymax", BCKind::Outflow);
  TransportOptions o = opts(lim, rk, 0.45);
  o.composition = composition;
  o.fused = fused;
  TransportT<E> tr(m, 2, o, bcs, exchange);
  CellFieldIn<M> q = cell_field<M>(m, 2, [](Real x, Real y, int k) {
    return (x > 0.3 && x < 0.7 && y > 0.2 && y < 0.8) ? (k == 0 ? 0.3 : 0.1) : (k == 1 ? 0.02 : 0.02 * x);
  });
  // Converging on the xmax wall below y = 0.5, leaving through ymax above it.
  ScalarFieldIn<M> U = face_flux<M>(m, [](Real x, Real y, Real) {
    return std::array<Real, 3>{1.0 - 0.5 * x * y, 0.8 * y * x, 0};
  });
  auto hU = granflow_test::host(U);
  auto hfc = granflow_test::host(m.face_cells);
  // A volume-neutral exchange that depends on the stage state: class 0 one way, class 1 back.
  typename TransportT<E>::ExchangeHook hook = [&](const ConstCellFieldIn<M>& qs, const FaceFieldIn<M>& G) {
    auto hq = granflow_test::host(qs);
    auto hG = Kokkos::create_mirror_view(G);
    Kokkos::deep_copy(hG, 0.0);
    for (Index f = 0; f < m.n_interior_faces; ++f) {
      const Index a = hfc(f, 0), b = hfc(f, 1);
      const Real g = 0.4 * std::fabs(hU(f)) * (hq(a, 0) * hq(b, 1) - hq(b, 0) * hq(a, 1));
      hG(f, 0) = g;
      hG(f, 1) = -g;
    }
    Kokkos::deep_copy(G, hG);
  };
  const Real dt = tr.stable_dt(U);
  for (int s = 0; s < 40; ++s) tr.step(q, U, dt, exchange ? hook : nullptr);
  FusedRun<E> r;
  auto h = granflow_test::host(q);
  for (Index c = 0; c < m.n_owned; ++c)
    for (int k = 0; k < 2; ++k) r.q.push_back(h(c, k));
  for (const auto& p : tr.boundary_outflow()) r.outflow.insert(r.outflow.end(), p.begin(), p.end());
  r.limited = tr.limited_stages();
  r.fused = tr.fused_stages();
  r.fallbacks = tr.fused_fallbacks();
  return r;
}
}  // namespace

TYPED_TEST(Transport, FusedStageIsBitwiseTheGeneralPath) {
  using E = TypeParam;
  const Mesh m = square(24);
  long fallbacks = 0;
  std::vector<Real> without_exchange;
  for (auto lim : {kernels::Limiter::Upwind, kernels::Limiter::VanLeer})
    for (int rk : {1, 2, 3})
      for (bool composition : {false, true})
        for (bool exchange : {false, true}) {
          if (composition && lim == kernels::Limiter::Upwind) continue;  // composition is a MUSCL option
          SCOPED_TRACE("limiter " + std::to_string(static_cast<int>(lim)) + " rk " + std::to_string(rk) +
                       (composition ? " composition" : " fractions") + (exchange ? " with exchange" : ""));
          const FusedRun<E> general = fused_run<E>(m, lim, rk, composition, exchange, false);
          const FusedRun<E> fused = fused_run<E>(m, lim, rk, composition, exchange, true);
          EXPECT_EQ(general.fused, 0);
          EXPECT_GT(fused.fused, 0) << "the fused pass never ran";
          EXPECT_EQ(fused.fused + fused.fallbacks, 40L * rk);
          EXPECT_EQ(fused.limited, general.limited);
          EXPECT_EQ(fused.fallbacks, general.limited) << "the fused pass hands over exactly the limited stages";
          fallbacks += fused.fallbacks;
          if (!exchange)
            without_exchange = fused.q;
          else
            EXPECT_NE(fused.q, without_exchange) << "the exchange flux changed nothing";
          std::printf("limiter %d rk %d %s%s: %ld fused stages, %ld handed to the general path\n", static_cast<int>(lim), rk,
                      composition ? "composition" : "fractions", exchange ? " + exchange" : "", fused.fused, fused.fallbacks);
          ASSERT_EQ(fused.q.size(), general.q.size());
          std::size_t differ = 0;
          for (std::size_t i = 0; i < general.q.size(); ++i) differ += fused.q[i] != general.q[i] ? 1 : 0;
          EXPECT_EQ(differ, 0u) << "fractions not bitwise equal";
          ASSERT_EQ(fused.outflow.size(), general.outflow.size());
          for (std::size_t i = 0; i < general.outflow.size(); ++i) EXPECT_EQ(fused.outflow[i], general.outflow[i]);
        }
  EXPECT_GT(fallbacks, 0) << "the limiter never acted: the hand-over to the general path was not exercised";
}


// Gather-based kernels promise the same bits on every space (cell_update.hpp: each cell sums its
// faces in a fixed order; the limiter's reductions are min/max, exact in any order). RK3 steps
// with MUSCL/superbee, active packing and positivity limiting, inflow and outflow, on each space
// of the build, against the first space: the fractions bitwise; the boundary outflow sums
// (compensated sums, whose order follows the space's reduction) to 1e-15 relative.
namespace {
struct StepResult {
  std::vector<Real> q;
  std::vector<double> outflow;
  long limited = 0;
};
template <class E>
StepResult steps_on(const Mesh& m) {
  using M = MemOf<E>;
  auto bcs = all_walls(m);
  set_bc(bcs, m, "xmin", BCKind::Inflow, {0.2, 0.4});
  set_bc(bcs, m, "xmax", BCKind::Outflow);
  TransportT<E> tr(m, 2, opts(kernels::Limiter::Superbee, 3, 0.99), bcs, false);
  CellFieldIn<M> q = cell_field<M>(m, 2, [](Real x, Real y, int k) {
    return (x > 0.3 && x < 0.7 && y > 0.2 && y < 0.8) ? (k == 0 ? 0.64 : 0.0) : (k == 1 ? 0.1 : 0.0);
  });
  ScalarFieldIn<M> U = face_flux<M>(m, [](Real x, Real y, Real) { return std::array<Real, 3>{1.0, 0.5 * std::sin(6 * y), 0}; });
  const Real dt = tr.stable_dt(U);
  for (int s = 0; s < 20; ++s) tr.step(q, U, dt);
  StepResult r;
  auto h = granflow_test::host(q);
  for (Index c = 0; c < m.n_owned; ++c)
    for (int k = 0; k < 2; ++k) r.q.push_back(h(c, k));
  for (const auto& p : tr.boundary_outflow()) r.outflow.insert(r.outflow.end(), p.begin(), p.end());
  r.limited = tr.limited_stages();
  return r;
}
}  // namespace

TEST(TransportAcrossSpaces, StepsMatchTheFirstSpaceBitwise) {
  Mesh m = square(24);
  std::vector<std::string> names;
  std::vector<StepResult> runs;
  granflow_test::for_each_space([&](auto space) {
    names.push_back(decltype(space)::name());
    runs.push_back(steps_on<decltype(space)>(m));
  });
  ASSERT_GT(runs[0].limited, 0) << "the limiter must be active for the comparison to cover it";
  GRANFLOW_SKIP_IF_ONE_SPACE();  // the runs above are made (and checked) in every build
  for (std::size_t s = 1; s < runs.size(); ++s) {
    SCOPED_TRACE(names[s] + " against " + names[0]);
    EXPECT_EQ(runs[s].limited, runs[0].limited);
    ASSERT_EQ(runs[s].q.size(), runs[0].q.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < runs[0].q.size(); ++i) differ += runs[s].q[i] != runs[0].q[i] ? 1 : 0;
    EXPECT_EQ(differ, 0u) << "values not bitwise equal";
    for (std::size_t i = 0; i < runs[0].outflow.size(); ++i)
      EXPECT_NEAR(runs[s].outflow[i], runs[0].outflow[i], 1e-15 * (std::fabs(runs[0].outflow[i]) + 1e-300));
  }
}

}  // namespace transport_tests
