// Segregation physics: the logistic equilibrium of percolation against diffusion in steady
// uniform shear (with mesh convergence), zero drift for one class or equal sizes, exact volume
// neutrality of the pairwise exchange for N classes, each mechanism off removing its effect,
// and two equal-size classes behaving exactly like one.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "backends.hpp"
#include "core/generators.hpp"
#include "models/segregation/segregation.hpp"
#include "models/transport/transport.hpp"

// A named namespace: the suite Segregation below hides granflow::Segregation inside it.
namespace segregation_tests {
using namespace granflow;

namespace {

using HostCell = Kokkos::View<Real**, Layout, HostMemSpace>;
constexpr Real kDs = 2.6e-3, kDl = 5.2e-3, kPhi = 0.6, kL = 0.02;

Mesh column(Index n) {
  BoxSpec b;
  b.n = {1, 1, n};
  b.hi = {kL / n, kL / n, kL};
  return build_mesh(box_source(b));
}

template <class M>
ScalarFieldIn<M> uniform(Index n, Real v) {
  ScalarFieldIn<M> s("gdot", n);
  Kokkos::deep_copy(s, v);
  return s;
}

template <class M>
CellFieldIn<M> fill(const Mesh& m, const std::vector<Real>& c) {
  CellFieldIn<M> q("q", m.n_local, static_cast<int>(c.size()));
  auto h = Kokkos::create_mirror_view(q);
  for (Index i = 0; i < m.n_local; ++i)
    for (std::size_t k = 0; k < c.size(); ++k) h(i, k) = kPhi * c[k];
  Kokkos::deep_copy(q, h);
  return q;
}

TransportOptions opts() {
  TransportOptions o;
  o.limiter = kernels::Limiter::Upwind;
  o.rk_order = 1;
  o.phi_max = 0.64;
  return o;
}

// Runs segregation alone (no bulk flow) to time t_end; checks bounds every step.
template <class E>
void run(const Mesh& m, CellFieldIn<MemOf<E>>& q, SegregationT<E>& seg, Real t_end) {
  TransportT<E> tr(m, static_cast<int>(q.extent(1)), opts(), std::vector<PatchBC>(m.patches.size()), true);
  ScalarFieldIn<MemOf<E>> U("U", m.n_faces);
  Real t = 0;
  while (t < t_end) {
    const Real dt = std::min(seg.stable_dt(q, 0.4), t_end - t);
    tr.step(q, U, dt, seg.hook());
    t += dt;
    tr.check(q, t, "f");  // f_i >= 0 and sum f <= phi_max throughout (throws otherwise)
  }
}

// Exact steady profile of the coarse concentration c(z) for percolation + diffusion:
// phi c (1-c) S gdot = phi C_D gdot dbar(c)^2 dc/dz, dbar = a + b c (a = d_s, b = d_l - d_s), so
// z(c) = z0 + (C_D/S) [a^2 ln(c/(1-c)) - (2ab + b^2) ln(1-c) - b^2 c],  S = C_S d_s ln(d_l/d_s).
struct Logistic {
  Real CD = 0.042, CS = 0.26, z0 = 0;
  Real F(Real c) const {
    const Real a = kDs, b = kDl - kDs, S = CS * kDs * std::log(kDl / kDs);
    return CD / S * (a * a * std::log(c / (1 - c)) - (2 * a * b + b * b) * std::log(1 - c) - b * b * c);
  }
  Real c_at(Real z) const {
    Real lo = 1e-300, hi = 1 - 1e-16;
    for (int i = 0; i < 200; ++i) {
      const Real mid = 0.5 * (lo + hi);
      (z0 + F(mid) < z ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  Real cell_mean(Real z0c, Real z1c) const {  // 16-point midpoint average
    Real s = 0;
    for (int i = 0; i < 16; ++i) s += c_at(z0c + (i + 0.5) / 16 * (z1c - z0c));
    return s / 16;
  }
};

// L1 error (relative to the inventory) of the steady coarse concentration on n cells.
template <class E>
Real logistic_error(Index n) {
  using M = MemOf<E>;
  Mesh m = column(n);
  SegregationOptions o;
  o.shear = false;
  SegregationT<E> seg(m, {kDs, kDl}, o);
  const ScalarFieldIn<M> g = uniform<M>(m.n_local, 10.0);
  seg.set_shear_rate(g);
  CellFieldIn<M> q = fill<M>(m, {0.5, 0.5});
  // Segregation speed S gdot = 4.7 mm/s crosses the 20 mm column in ~4 s; 12 s is steady.
  run(m, q, seg, 12.0);
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
  // z0 from the inventory: the exact profile holds the same coarse volume.
  Logistic ex;
  Real lo = -kL, hi = 2 * kL;
  for (int it = 0; it < 100; ++it) {
    ex.z0 = 0.5 * (lo + hi);
    Real inv = 0;
    for (Index i = 0; i < n; ++i) inv += ex.cell_mean(i * kL / n, (i + 1) * kL / n);
    (inv / n > 0.5 ? lo : hi) = ex.z0;
  }
  Real err = 0;
  for (Index i = 0; i < n; ++i) {
    const Index c = i;  // box cells are numbered bottom to top along z for a 1 x 1 x n box
    const Real z = m.cell_centroid_host(c, 2);
    const Index layer = static_cast<Index>(z / (kL / n));
    const Real cn = h(c, 1) / (h(c, 0) + h(c, 1));
    err += std::fabs(cn - ex.cell_mean(layer * kL / n, (layer + 1) * kL / n)) / n;
  }
  return err / 0.5;
}

// One suite per execution space of the build (tests/backends.hpp): Segregation.Name<Kokkos::Serial>, ...
template <class E>
struct Segregation : ::testing::Test {};
TYPED_TEST_SUITE(Segregation, granflow_test::ExecSpaces);

}  // namespace

TYPED_TEST(Segregation, LogisticEquilibriumConverges) {
  using E = TypeParam;
  // First-order upwinded exchange: the L1 error falls roughly linearly with the cell size. The
  // bound 0.05 at 64 cells (dz = 0.23 lambda) is a few times the measured error, and each
  // doubling must cut the error by at least 1.5x (order >= 0.58), so a wrong lambda (a
  // factor 2 in C_D or C_S) or a sign error fails.
  const Real e32 = logistic_error<E>(32), e64 = logistic_error<E>(64), e128 = logistic_error<E>(128);
  std::printf("logistic L1 error: 32 cells %.4g, 64 cells %.4g, 128 cells %.4g\n", e32, e64, e128);
  EXPECT_LT(e64, 0.05);
  EXPECT_GT(e32 / e64, 1.5);
  EXPECT_GT(e64 / e128, 1.5);
}

TYPED_TEST(Segregation, CoarseRisesAndMechanismsSwitchOff) {
  using E = TypeParam;
  using M = MemOf<E>;
  Mesh m = column(20);
  const ScalarFieldIn<M> g = uniform<M>(m.n_local, 10.0);
  auto top_coarse = [&](SegregationOptions o) {
    SegregationT<E> seg(m, {kDs, kDl}, o);
    seg.set_shear_rate(g);
    CellFieldIn<M> q = fill<M>(m, {0.5, 0.5});
    run(m, q, seg, 1.0);
    auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
    Real zt = -1, ct = 0;
    for (Index c = 0; c < m.n_local; ++c)
      if (m.cell_centroid_host(c, 2) > zt) {
        zt = m.cell_centroid_host(c, 2);
        ct = h(c, 1) / (h(c, 0) + h(c, 1));
      }
    return ct;
  };
  SegregationOptions perc;
  perc.shear = false;
  perc.diffusion = false;
  EXPECT_GT(top_coarse(perc), 0.9);  // coarse rise against gravity under percolation
  SegregationOptions off = perc;
  off.percolation = false;
  // All off: uniform stays uniform to round-off (no drift, no mixing).
  EXPECT_NEAR(top_coarse(off), 0.5, 1e-14);
  SegregationOptions dif = off;
  dif.diffusion = true;
  EXPECT_NEAR(top_coarse(dif), 0.5, 1e-14);  // diffusion of a uniform mixture does nothing
}

TYPED_TEST(Segregation, ShearInducedDriftMovesCoarseToHighShear) {
  using E = TypeParam;
  using M = MemOf<E>;
  Mesh m = column(20);
  ScalarFieldIn<M> g("gdot", m.n_local);
  auto hg = Kokkos::create_mirror_view(g);
  for (Index c = 0; c < m.n_local; ++c) hg(c) = 1.0 + 50.0 * m.cell_centroid_host(c, 2) / kL;  // rises with z
  Kokkos::deep_copy(g, hg);
  auto coarse_centre = [&](bool on) {
    SegregationOptions o;
    o.percolation = false;
    o.diffusion = false;
    o.shear = on;
    o.C_K = 1.0;
    SegregationT<E> seg(m, {kDs, kDl}, o);
    seg.set_shear_rate(g);
    CellFieldIn<M> q = fill<M>(m, {0.5, 0.5});
    run(m, q, seg, 0.5);
    auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
    Real zc = 0, s = 0;
    for (Index c = 0; c < m.n_local; ++c) {
      zc += h(c, 1) * m.cell_centroid_host(c, 2);
      s += h(c, 1);
    }
    return zc / s;
  };
  EXPECT_GT(coarse_centre(true), 0.5 * kL + 1e-4);     // coarse centre of mass moves up-gradient
  EXPECT_NEAR(coarse_centre(false), 0.5 * kL, 1e-15);  // switched off: nothing moves
}

TYPED_TEST(Segregation, ExchangeIsVolumeNeutralAndZeroForEqualSizes) {
  using E = TypeParam;
  using M = MemOf<E>;
  Mesh m = column(30);
  std::mt19937 rng(7);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  CellFieldIn<M> q("q", m.n_local, 3);
  auto h = Kokkos::create_mirror_view(q);
  ScalarFieldIn<M> g("gdot", m.n_local);
  auto hg = Kokkos::create_mirror_view(g);
  for (Index c = 0; c < m.n_local; ++c) {
    Real a = u(rng), b = u(rng), d = u(rng), s = a + b + d, phi = 0.64 * u(rng);
    h(c, 0) = phi * a / s;
    h(c, 1) = phi * b / s;
    h(c, 2) = phi * d / s;
    hg(c) = 20 * u(rng);
  }
  Kokkos::deep_copy(q, h);
  Kokkos::deep_copy(g, hg);
  {
    SegregationT<E> seg(m, {1e-3, 2e-3, 4e-3}, SegregationOptions{});
    seg.set_shear_rate(g);
    FaceFieldIn<M> G("G", m.n_faces, 3);
    seg.exchange(q, G);
    auto hG = Kokkos::create_mirror_view_and_copy(HostMemSpace(), G);
    Real worst = 0, scale = 0;
    for (Index f = 0; f < m.n_interior_faces; ++f) {
      worst = std::max(worst, std::fabs(hG(f, 0) + hG(f, 1) + hG(f, 2)));
      scale = std::max(scale, std::fabs(hG(f, 0)));
    }
    EXPECT_GT(scale, 0.0);
    EXPECT_LE(worst, 1e-15 * scale);  // sum_k G = 0 face by face: phi untouched, sum c u_seg = 0
  }
  {
    SegregationOptions o;
    o.diffusion = false;  // diffusion mixes equal sizes (no segregation), drifts must vanish
    SegregationT<E> seg(m, {3e-3, 3e-3, 3e-3}, o);
    seg.set_shear_rate(g);
    FaceFieldIn<M> G("G", m.n_faces, 3);
    seg.exchange(q, G);
    auto hG = Kokkos::create_mirror_view_and_copy(HostMemSpace(), G);
    for (Index f = 0; f < m.n_faces; ++f)
      for (int k = 0; k < 3; ++k) ASSERT_EQ(hG(f, k), 0.0);
  }
  {
    SegregationT<E> one(m, {3e-3}, SegregationOptions{});
    EXPECT_FALSE(one.active());  // a single class has no drift at all
    EXPECT_FALSE(static_cast<bool>(one.hook()));
  }
}

TYPED_TEST(Segregation, EqualSizeClassesBehaveLikeOne) {
  using E = TypeParam;
  using M = MemOf<E>;
  Mesh m = column(24);
  const ScalarFieldIn<M> g = uniform<M>(m.n_local, 10.0);
  SegregationOptions o;
  SegregationT<E> two(m, {kDs, kDl}, o), three(m, {kDs, kDl, kDl}, o);
  two.set_shear_rate(g);
  three.set_shear_rate(g);
  CellFieldIn<M> q2 = fill<M>(m, {0.5, 0.5});
  CellFieldIn<M> q3 = fill<M>(m, {0.5, 0.2, 0.3});
  run(m, q2, two, 2.0);
  run(m, q3, three, 2.0);
  auto h2 = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q2);
  auto h3 = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q3);
  Real worst = 0;
  for (Index c = 0; c < m.n_local; ++c) {
    worst = std::max(worst, std::fabs(h2(c, 0) - h3(c, 0)));
    worst = std::max(worst, std::fabs(h2(c, 1) - h3(c, 1) - h3(c, 2)));
  }
  // The pairwise forms are linear in the partner's concentration, so splitting a class changes
  // nothing beyond round-off (the time steps agree too: the rates do not depend on the split).
  EXPECT_LT(worst, 1e-12);
}

}  // namespace segregation_tests
