// SPDX-License-Identifier: BSD-3-Clause
// Segregation physics: Gray & Thornton's complete segregation of a uniformly sheared column (time,
// interface, first-order convergence), the logistic equilibrium of percolation against diffusion
// in steady uniform shear (profile and 10-90 % width, with mesh convergence), the power-law
// equilibrium of the shear-gradient drift against diffusion, zero drift for one class or equal
// sizes, exact volume neutrality of the pairwise exchange for N classes, each mechanism off
// removing its effect, and two equal-size classes behaving exactly like one.
#include <gtest/gtest.h>

#include <algorithm>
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

using HostCell = Kokkos::View<Real**, ClassLayout, HostMemSpace>;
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

// The steady coarse concentration on n cells against the exact profile: the L1 error (relative
// to the inventory) and the 10-90 % width (c = 0.1 to 0.9 crossings, linear between centroids).
struct LogisticResult {
  Real l1 = 0, width = 0;
};
template <class E>
LogisticResult logistic_run(Index n) {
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
  LogisticResult r;
  std::vector<std::pair<Real, Real>> zc;
  for (Index i = 0; i < n; ++i) {
    const Index c = i;  // box cells are numbered bottom to top along z for a 1 x 1 x n box
    const Real z = m.cell_centroid_host(c, 2);
    const Index layer = static_cast<Index>(z / (kL / n));
    const Real cn = h(c, 1) / (h(c, 0) + h(c, 1));
    r.l1 += std::fabs(cn - ex.cell_mean(layer * kL / n, (layer + 1) * kL / n)) / n / 0.5;
    zc.emplace_back(z, cn);
  }
  std::sort(zc.begin(), zc.end());
  auto crossing = [&](Real level) {
    for (std::size_t i = 0; i + 1 < zc.size(); ++i)
      if (zc[i].second <= level && zc[i + 1].second > level)
        return zc[i].first + (level - zc[i].second) / (zc[i + 1].second - zc[i].second) * (zc[i + 1].first - zc[i].first);
    return -1.0;
  };
  r.width = crossing(0.9) - crossing(0.1);
  return r;
}

// Gray & Thornton (2005), uniform shear, segregation only: with percolation flux q c (1-c)
// (q = S gdot, c the fines concentration, fines down), a column of height H mixed at c0 between
// impermeable ends splits into pure fines below, pure coarse above and the mixed layer between
// two shocks: the lower one rises at q c0, the upper one falls at q (1 - c0), so they meet at
// t* = H / q at height c0 H. The mixed volume c0 (1-c0) (H - q t) falls linearly to zero at t*.
struct GrayThornton {
  Real H = kL, c0 = 0.3, q = 0;
  Real fines_at(Real z, Real t) const {
    const Real zb = q * c0 * t, zt = H - q * (1 - c0) * t;
    if (zb >= zt) return z < c0 * H ? 1.0 : 0.0;
    return z < zb ? 1.0 : (z < zt ? c0 : 0.0);
  }
  Real cell_mean(Real z0, Real z1, Real t) const {
    Real s = 0;
    for (int i = 0; i < 64; ++i) s += fines_at(z0 + (i + 0.5) / 64 * (z1 - z0), t);
    return s / 64;
  }
};

struct GTResult {
  Real t_star = 0;      // zero of the linear fit of the mixed volume (samples between 25 % and 75 %)
  Real l1_half = 0;     // L1 error of the fines concentration at t* / 2 (relative to H)
  Real interface = 0;   // height of the c = 1/2 crossing at 1.5 t*
};

template <class E>
GTResult gray_thornton(Index n, const GrayThornton& ex) {
  using M = MemOf<E>;
  Mesh m = column(n);
  SegregationOptions o;
  o.shear = false;
  o.diffusion = false;
  SegregationT<E> seg(m, {kDs, kDl}, o);
  const ScalarFieldIn<M> g = uniform<M>(m.n_local, 10.0);
  seg.set_shear_rate(g);
  CellFieldIn<M> q = fill<M>(m, {ex.c0, 1 - ex.c0});
  TransportT<E> tr(m, 2, opts(), std::vector<PatchBC>(m.patches.size()), true);
  ScalarFieldIn<M> U("U", m.n_faces);
  const Real t_star = ex.H / ex.q;
  std::vector<Real> ts, mixed;
  GTResult r;
  auto profile = [&](auto&& f) {
    auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
    for (Index c = 0; c < m.n_local; ++c) f(c, h(c, 0) / (h(c, 0) + h(c, 1)));
  };
  Real t = 0;
  bool half_done = false;
  while (t < 1.5 * t_star) {
    Real stop = 1.5 * t_star;
    if (!half_done) stop = 0.5 * t_star;
    const Real dt = std::min(seg.stable_dt(q, 0.4), stop - t);
    tr.step(q, U, dt, seg.hook());
    t += dt;
    tr.check(q, t, "f");
    Real mix = 0;
    profile([&](Index, Real c) { mix += c * (1 - c) / n; });
    ts.push_back(t);
    mixed.push_back(mix / (ex.c0 * (1 - ex.c0)));
    if (!half_done && t >= 0.5 * t_star * (1 - 1e-12)) {
      half_done = true;
      profile([&](Index c, Real cn) {
        const Real z = m.cell_centroid_host(c, 2), h = ex.H / n;
        const Index layer = static_cast<Index>(z / h);
        r.l1_half += std::fabs(cn - ex.cell_mean(layer * h, (layer + 1) * h, t)) / n;
      });
    }
  }
  // Least-squares line through the mixed volume between 75 % and 25 % of its start.
  Real sx = 0, sy = 0, sxx = 0, sxy = 0, k = 0;
  for (std::size_t i = 0; i < ts.size(); ++i)
    if (mixed[i] <= 0.75 && mixed[i] >= 0.25) {
      sx += ts[i];
      sy += mixed[i];
      sxx += ts[i] * ts[i];
      sxy += ts[i] * mixed[i];
      k += 1;
    }
  const Real slope = (k * sxy - sx * sy) / (k * sxx - sx * sx), icpt = (sy - slope * sx) / k;
  r.t_star = -icpt / slope;
  // The fines/coarse interface: where c crosses 1/2 (cells bottom to top).
  std::vector<std::pair<Real, Real>> zc;
  profile([&](Index c, Real cn) { zc.emplace_back(m.cell_centroid_host(c, 2), cn); });
  std::sort(zc.begin(), zc.end());
  for (std::size_t i = 0; i + 1 < zc.size(); ++i)
    if (zc[i].second >= 0.5 && zc[i + 1].second < 0.5)
      r.interface = zc[i].first + (zc[i].second - 0.5) / (zc[i].second - zc[i + 1].second) * (zc[i + 1].first - zc[i].first);
  return r;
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
  const LogisticResult r32 = logistic_run<E>(32), r64 = logistic_run<E>(64), r128 = logistic_run<E>(128),
                       r256 = logistic_run<E>(256);
  const Real e32 = r32.l1, e64 = r64.l1, e128 = r128.l1;
  // The exact 10-90 % width F(0.9) - F(0.1); with dbar held fixed it would be 2 ln 9 D/q = 4.39 D/q
  // (Gray & Thornton 2005's logistic); here D = C_D gdot dbar(c)^2 varies 4x across the profile.
  const Logistic ex;
  const Real w = ex.F(0.9) - ex.F(0.1);
  const Real w_err[3] = {std::fabs(r64.width / w - 1), std::fabs(r128.width / w - 1), std::fabs(r256.width / w - 1)};
  std::printf("logistic L1 error: 32 cells %.4g, 64 cells %.4g, 128 cells %.4g; 10-90 width %.4f mm exact, "
              "%.4f / %.4f / %.4f mm on 64 / 128 / 256 cells\n", e32, e64, e128, 1e3 * w, 1e3 * r64.width,
              1e3 * r128.width, 1e3 * r256.width);
  EXPECT_LT(e64, 0.05);
  EXPECT_GT(e32 / e64, 1.5);
  EXPECT_GT(e64 / e128, 1.5);
  // The upwinded exchange adds a numerical diffusivity q h / 2, so the width is too large by about
  // q h / (2 D): 11 % at 64 cells, 5.5 % at 128, 2.8 % at 256 (h = 0.078 mm, 1/80 of the width).
  EXPECT_LT(w_err[2], 0.05);
  EXPECT_GT(w_err[0] / w_err[1], 1.8);  // first order
  EXPECT_GT(w_err[1] / w_err[2], 1.8);
}

TYPED_TEST(Segregation, GrayThorntonCompleteSegregationTimeAndInterface) {
  using E = TypeParam;
  GrayThornton ex;
  ex.q = 0.26 * kDs * std::log(kDl / kDs) * 10.0;  // S gdot: C_S d_s ln(d_l/d_s) at gdot = 10 1/s
  const Real t_star = ex.H / ex.q;
  GTResult r[3] = {gray_thornton<E>(80, ex), gray_thornton<E>(160, ex), gray_thornton<E>(320, ex)};
  Real e_t[3], e_z[3];
  for (int i = 0; i < 3; ++i) {
    e_t[i] = std::fabs(r[i].t_star / t_star - 1);
    e_z[i] = std::fabs(r[i].interface / (ex.c0 * ex.H) - 1);
    std::printf("Gray-Thornton %d cells: t* %.4f s (exact %.4f, error %.3g), interface %.3f mm (exact %.3f), "
                "L1 at t*/2 %.4g\n",
                80 << i, r[i].t_star, t_star, e_t[i], 1e3 * r[i].interface, 1e3 * ex.c0 * ex.H, r[i].l1_half);
    EXPECT_LT(e_t[i], 0.05);
    EXPECT_LT(e_z[i], 0.05);
  }
  // First order: the shocks are smeared over a fixed number of cells, so the profile error and
  // the time error halve with the cell size (ratio >= 1.7 allows the pre-asymptotic wobble).
  EXPECT_GT(r[0].l1_half / r[1].l1_half, 1.7);
  EXPECT_GT(r[1].l1_half / r[2].l1_half, 1.7);
  EXPECT_GT(e_t[0] / e_t[1], 1.7);
  EXPECT_GT(e_t[1] / e_t[2], 1.7);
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

namespace {
// Steady coarse concentration under the shear-gradient drift against diffusion, on n cells with
// gdot(z) = 5 + 20 z / L: the largest |logit c - (Pe ln gdot + K)| over cells, K fitted (the
// mean offset), Pe = C_K ln(d_l/d_s) / C_D.
template <class E>
Real shear_gradient_equilibrium_error(Index n, Real C_K) {
  using M = MemOf<E>;
  Mesh m = column(n);
  ScalarFieldIn<M> g("gdot", m.n_local);
  auto hg = Kokkos::create_mirror_view(g);
  for (Index c = 0; c < m.n_local; ++c) hg(c) = 5.0 + 20.0 * m.cell_centroid_host(c, 2) / kL;
  Kokkos::deep_copy(g, hg);
  SegregationOptions o;
  o.percolation = false;
  o.C_K = C_K;
  o.gdot_c = 1e-12;  // chi = 1 to round-off: the pure form
  SegregationT<E> seg(m, {kDs, kDl}, o);
  seg.set_shear_rate(g);
  CellFieldIn<M> q = fill<M>(m, {0.5, 0.5});
  run(m, q, seg, 60.0);  // 1.4 diffusion times L^2 / D: the slowest mode is down by exp(-14)
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
  const Real pe = C_K * std::log(kDl / kDs) / 0.042;
  std::vector<Real> r(n);
  Real mean = 0;
  for (Index c = 0; c < n; ++c) {
    const Real cl = h(c, 1) / (h(c, 0) + h(c, 1));
    r[c] = std::log(cl / (1 - cl)) - pe * std::log(hg(c));
    mean += r[c] / n;
  }
  Real worst = 0;
  for (Real x : r) worst = std::max(worst, std::fabs(x - mean));
  return worst;
}
}  // namespace

// The shear-gradient drift against diffusion has the exact equilibrium c_l / (1 - c_l) ~ gdot^Pe
// (zero net flux: c(1-c) C_K ln(d_l/d_s) dbar^2 gdot' = C_D gdot dbar^2 c'; dbar cancels). With
// C_K = 0.1 (Pe = 1.65) the logit of the steady profile follows Pe ln gdot to within the
// discretisation error, which halves with the cell size (the drift is upwinded; measured 0.085,
// 0.046, 0.024 on 32, 64, 128 cells).
TYPED_TEST(Segregation, ShearGradientEquilibriumIsAPowerOfTheShearRate) {
  using E = TypeParam;
  const Real e32 = shear_gradient_equilibrium_error<E>(32, 0.1), e64 = shear_gradient_equilibrium_error<E>(64, 0.1),
             e128 = shear_gradient_equilibrium_error<E>(128, 0.1);
  std::printf("shear-gradient equilibrium: max logit error %.3g / %.3g / %.3g on 32 / 64 / 128 cells (logit range %.2f)\n",
              e32, e64, e128, 0.1 * std::log(2.0) / 0.042 * std::log(25.0 / 5.0));
  EXPECT_LT(e128, 0.03);  // 1 % of the logit's range over the column (measured 0.024)
  EXPECT_GT(e32 / e64, 1.7);
  EXPECT_GT(e64 / e128, 1.7);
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
