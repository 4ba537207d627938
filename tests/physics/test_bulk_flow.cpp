// SPDX-License-Identifier: BSD-3-Clause
// Kinematic bulk flow checks: the Nedderman–Tüzün field satisfies its continuity equation with a
// height-dependent B, the channel fluxes are discretely divergence-free in the full flowing cells
// of a wedge and of a 3D bin, the outlet carries the prescribed rate, the material outside the
// channel is stagnant, the step budgets keep every cell within its bounds, the Beverloo rate
// has its closed form, the shear-band filter is a Gaussian of its width, and the channel's shear
// rate converges under refinement with it (and does not without it).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "backends.hpp"
#include "core/bin_mesh.hpp"
#include "core/error.hpp"
#include "core/generators.hpp"
#include "core/partition.hpp"
#include "models/bulk_flow/kinematic.hpp"

using namespace granflow;

namespace {

template <class M>
CellFieldIn<M> full_bin(const Mesh& m, Real phi) {
  CellFieldIn<M> q("q", m.n_local, 2);
  Kokkos::deep_copy(q, 0.5 * phi);
  return q;
}

template <class V>
Real patch_sum(const Mesh& m, const V& U, const std::string& name) {
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), U);
  const Patch& p = m.patch(name);
  Real s = 0;
  for (Index f = p.face_begin; f < p.face_end; ++f) s += h(f);
  return s;
}

template <class E>
void check_channel(const Mesh& m, Real sector) {
  KinematicOptions o;
  o.B0_m = 0.009;
  const Real phi = 0.64 * (1 - 1e-3);
  KinematicFlowT<E> flow(m, o, phi, 2.8e-3, sector);
  CellFieldIn<MemOf<E>> q = full_bin<MemOf<E>>(m, phi);
  flow.update(q);
  const Real dt = 0.5 / flow.bulk_rate();
  flow.build_step_flux(dt, 0.7);
  const FlowStats st = flow.stats();
  // Full channel cells below full cells receive exactly what they give (same q_col on every
  // face of a column): only round-off of one subtraction remains.
  EXPECT_LT(st.max_divergence, 1e-12);
  EXPECT_GT(st.channel_columns, 0);
  EXPECT_GT(st.flowing_cells, 0);
  // The full bin delivers the prescribed packed rate through the orifice.
  EXPECT_NEAR(patch_sum(m, flow.kinematic_flux(), "orifice"), 2.8e-3 * sector, 1e-12 * 2.8e-3 * sector + 1e-18);
  // Stagnant material exists (everything outside the channel under a flat top) and the axis flows.
  auto s = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.state());
  Index stagnant = 0;
  for (Index c = 0; c < m.n_owned; ++c) stagnant += s(c) == 0 ? 1 : 0;
  EXPECT_GT(stagnant, m.n_owned / 2);
  // No cell can overfill or empty in the step: solids in - out per cell within [-theta phi V, room].
  auto U = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.transport_flux());
  auto ph = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.phi());
  auto fc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_cells);
  auto vol = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_volume);
  std::vector<Real> net(m.n_local, 0.0), out(m.n_local, 0.0);
  for (Index f = 0; f < m.n_faces; ++f) {
    const Index a = fc(f, 0), b = fc(f, 1);
    const Index d = (U(f) >= 0 || b < 0) ? a : b;
    const Real j = std::fabs(U(f)) * ph(d) * dt;
    const Index r = d == a ? b : a;
    net[d] -= j;
    out[d] += j;
    if (r >= 0) net[r] += j;
  }
  for (Index c = 0; c < m.n_owned; ++c) {
    EXPECT_LE(out[c], 0.7 * ph(c) * vol(c) * (1 + 1e-12));
    EXPECT_LE(ph(c) + net[c] / vol(c), phi * (1 + 1e-12));
  }
}

// The channel model on every execution space of the build (tests/backends.hpp): BulkFlow.Name<Kokkos::Serial>, ...
template <class E>
struct BulkFlow : ::testing::Test {};
TYPED_TEST_SUITE(BulkFlow, granflow_test::ExecSpaces);
}  // namespace

TEST(BulkFlow, NeddermanTuzunSatisfiesContinuity) {
  kernels::NTParams p{2.8e-3, 0.009, 0.02, 0.0375 * 0.0375};
  // Continuity of the kinematic model, div u = 0 with u = (B dw/dr, -w), by central differences.
  const Real h = 1e-5;
  for (Real z : {0.05, 0.3, 0.7})
    for (Real x : {0.01, 0.05, 0.12}) {
      Real u[3], a[3], b[3];
      Real div = 0;
      for (int d = 0; d < 3; ++d) {
        Real xp[3] = {x, 0.013, z}, xm[3] = {x, 0.013, z};
        xp[d] += h;
        xm[d] -= h;
        kernels::nt_velocity(p, xp[0], xp[1], xp[2], a);
        kernels::nt_velocity(p, xm[0], xm[1], xm[2], b);
        div += (a[d] - b[d]) / (2 * h);
      }
      kernels::nt_velocity(p, x, 0.013, z, u);
      // Derivatives scale as w / 1 cm; central differences with h = 1e-5 m are good to ~1e-7 of that,
      // while a wrong spread law (e.g. s' = 2B) leaves div ~ w / L.
      EXPECT_LT(std::fabs(div), 1e-5 * std::fabs(u[2]) / 0.01) << "x " << x << " z " << z;
    }
}

TYPED_TEST(BulkFlow, ChannelDivergenceFreeWedge) {
  WedgeBinSpec w;
  w.nr = 12;
  w.nz = 30;
  Mesh m = build_mesh(wedge_bin_source(w));
  check_channel<TypeParam>(m, std::sin(5.0 * M_PI / 180) / (2 * M_PI));
}

namespace {

// A small O-grid cylinder bin (n_core 4, n_ring 8, 12 layers) and the fraction of the paper's
// full bin it is (its sector for the outlet rate).
CylinderBinSpec small_cylinder_spec() {
  CylinderBinSpec c;
  c.n_core = 4;
  c.n_ring = 8;
  c.nz = 12;
  return c;
}
Real full_bin_sector(const Mesh& m) { return m.total_volume() / (M_PI * 0.275 * 0.275 * 0.77); }

}  // namespace

TYPED_TEST(BulkFlow, ChannelDivergenceFreeCylinder) {
  Mesh m = build_mesh(cylinder_bin_source(small_cylinder_spec()));
  check_channel<TypeParam>(m, full_bin_sector(m));
}

// The column topology of a 3D bin: every cell in exactly one column of nz cells, the tree's roots
// on the axis and every path ending at a root; the column partition keeps each column on one rank
// (its height is a sum up the column) and balances the cells within 1 % and two columns (block: one column); METIS
// also balances the channel columns' cells (a second constraint: they carry the channel kernels).
TEST(BulkFlow, ColumnPartitionKeepsColumnsWholeAndBalanced) {
  const CylinderBinSpec c = small_cylinder_spec();
  Mesh m = build_mesh(cylinder_bin_source(c));
  KinematicOptions o;
  const ColumnTopology topo = build_column_topology(m, o, full_bin_sector(m));
  const Index ncol = topo.columns();
  ASSERT_EQ(static_cast<Index>(topo.column_of_cell.size()), m.n_owned);
  EXPECT_EQ(ncol * c.nz, m.n_owned);
  std::vector<Index> per(ncol, 0);
  for (Index k : topo.column_of_cell) ++per[k];
  for (Index k = 0; k < ncol; ++k) EXPECT_EQ(per[k], c.nz) << "column " << k;
  EXPECT_EQ(topo.level_columns.size(), static_cast<std::size_t>(ncol));
  for (Index k = 0; k < ncol; ++k) {
    Index x = k, hops = 0;
    while (topo.parent[x] >= 0 && hops <= ncol) x = topo.parent[x], ++hops;
    EXPECT_LE(hops, ncol) << "column " << k << " is on a cycle";
  }
  // The round trip through the broadcast bytes keeps everything but the per-cell map.
  const ColumnTopology back = ColumnTopology::unpack(topo.pack());
  EXPECT_EQ(back.parent, topo.parent);
  EXPECT_EQ(back.parent_distance, topo.parent_distance);
  EXPECT_EQ(back.outlet_weight, topo.outlet_weight);
  EXPECT_EQ(back.weight_sum, topo.weight_sum);
  auto fc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_cells);
  for (PartitionMethod pm : {PartitionMethod::Metis, PartitionMethod::Block}) {
    if (pm == PartitionMethod::Metis && !metis_compiled()) continue;
    for (int parts : {2, 3, 4}) {
      SCOPED_TRACE(partition_method_name(pm) + " into " + std::to_string(parts));
      const std::vector<int> part = column_partition(m, topo, parts, pm);
      std::vector<int> col_part(ncol, -1);
      std::vector<Index> cells(parts, 0);
      for (Index cc = 0; cc < m.n_owned; ++cc) {
        const Index k = topo.column_of_cell[cc];
        if (col_part[k] < 0) col_part[k] = part[cc];
        EXPECT_EQ(part[cc], col_part[k]) << "column " << k << " is split";
        ++cells[part[cc]];
      }
      const double ideal = static_cast<double>(m.n_owned) / parts;
      for (int p = 0; p < parts; ++p) {
        EXPECT_GT(cells[p], 0);
        EXPECT_LE(cells[p], pm == PartitionMethod::Metis ? 1.01 * ideal + 2 * c.nz : ideal + c.nz) << "part " << p;
      }
      if (pm == PartitionMethod::Metis) {
        std::vector<Index> chan(parts, 0);
        Index total = 0;
        for (Index f : topo.outlet_faces) {
          chan[part[fc(f, 0)]] += c.nz;
          total += c.nz;
        }
        ASSERT_GE(topo.outlet_faces.size(), static_cast<std::size_t>(4 * parts));
        for (int p = 0; p < parts; ++p)
          EXPECT_LE(chan[p], 1.01 * total / parts + 2 * c.nz) << "part " << p << ": channel cells " << chan[p] << " of " << total;
      }
    }
  }
  EXPECT_THROW(column_partition(m, topo, ncol + 1, PartitionMethod::Block), InputError);
}

TEST(BulkFlow, BeverlooClosedForm) {
  // W/rho_b = C sqrt(g) (D0 - k d)^2.5: C = 0.58, k = 1.5, D0 = 0.075 m, d = 3.6 mm.
  const Real q = beverloo_volume_rate(0.58, 1.5, 0.075, 3.6e-3);
  EXPECT_NEAR(q, 0.58 * std::sqrt(9.80665) * std::pow(0.075 - 5.4e-3, 2.5), 1e-15);
  EXPECT_THROW(beverloo_volume_rate(0.58, 1.5, 0.005, 3.6e-3), std::domain_error);
}

// The channel and surface kernels gather per face or per cell in a fixed order (kernels/
// kinematic_flow.hpp) and reduce only with max/sum of integers, so one step's fluxes are the same
// bits on every space of the build: compared against the first space.
namespace {
template <class E>
std::vector<Real> step_flux_on(const Mesh& m) {
  KinematicOptions o;
  o.B0_m = 0.009;
  const Real phi = 0.64 * (1 - 1e-3);
  KinematicFlowT<E> flow(m, o, phi, 2.8e-3, full_bin_sector(m));
  CellFieldIn<MemOf<E>> q = full_bin<MemOf<E>>(m, phi);
  flow.update(q);
  flow.build_step_flux(0.5 / flow.bulk_rate(), 0.7);
  std::vector<Real> out;
  for (const auto* v : {&flow.transport_flux(), &flow.shear_rate(), &flow.column_surface()}) {
    auto h = granflow_test::host(*v);
    out.insert(out.end(), h.data(), h.data() + h.extent(0));
  }
  return out;
}
}  // namespace

TEST(BulkFlowAcrossSpaces, StepFluxesMatchTheFirstSpaceBitwise) {
  Mesh m = build_mesh(cylinder_bin_source(small_cylinder_spec()));
  std::vector<std::vector<Real>> runs;
  std::vector<std::string> names;
  granflow_test::for_each_space([&](auto space) {
    names.push_back(decltype(space)::name());
    runs.push_back(step_flux_on<decltype(space)>(m));
  });
  Real largest = 0;
  for (Real v : runs[0]) largest = std::max(largest, std::fabs(v));
  ASSERT_GT(largest, 0.0) << "the step moved nothing: nothing to compare";
  GRANFLOW_SKIP_IF_ONE_SPACE();  // the run above is made (and checked) in every build
  for (std::size_t s = 1; s < runs.size(); ++s) {
    ASSERT_EQ(runs[s].size(), runs[0].size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < runs[0].size(); ++i) differ += runs[s][i] != runs[0][i] ? 1 : 0;
    EXPECT_EQ(differ, 0u) << names[s] << " against " << names[0] << ": values not bitwise equal";
  }
}

namespace {
// A 1 x 1 x n column of height 0.1 m, g = 1 below z = 0.05 and 0 above.
template <class E>
std::vector<Real> filtered_step(Index n, Real sigma, Real& stiff, int& sweeps) {
  using M = MemOf<E>;
  BoxSpec b;
  b.n = {1, 1, n};
  b.hi = {0.1 / n, 0.1 / n, 0.1};
  Mesh m = build_mesh(box_source(b));
  auto mv = m.template views_in<M>();
  ScalarFieldIn<M> g("g", m.n_local), t("t", m.n_local), phi("phi", m.n_local);
  Kokkos::deep_copy(phi, 0.6);
  auto hg = Kokkos::create_mirror_view(g);
  for (Index c = 0; c < m.n_local; ++c) hg(c) = m.cell_centroid_host(c, 2) < 0.05 ? 1.0 : 0.0;
  Kokkos::deep_copy(g, hg);
  ScalarFieldIn<M> w("w", m.n_faces);
  kernels::shear_band_weights(E(), mv, w);
  stiff = kernels::shear_band_stiffness(E(), mv, w);
  sweeps = std::max(1, static_cast<int>(std::ceil(0.5 * sigma * sigma * stiff)));
  const Real alpha = 0.5 * sigma * sigma / sweeps;
  for (int k = 0; k < sweeps; ++k) {
    kernels::shear_band_sweep(E(), mv, kernels::FlowThresholds{}, alpha, w, phi, g, t);
    std::swap(g, t);
  }
  Kokkos::deep_copy(hg, g);
  std::vector<Real> out(m.n_local);
  for (Index c = 0; c < m.n_local; ++c) out[c] = hg(c);
  return out;
}
}  // namespace

// The shear-band filter is a Gaussian of standard deviation sigma: a step becomes
// erfc((z - z0) / (sigma sqrt 2)) / 2 (far from the ends), the integral is kept to round-off and
// the values stay in [0, 1]; the error against the erfc falls with the cell size (first order at
// least: the explicit sweeps are a forward-Euler heat equation with tau = sigma^2 / 2).
TYPED_TEST(BulkFlow, ShearBandFilterIsAGaussianOfTheBandWidth) {
  using E = TypeParam;
  const Real sigma = 0.008;
  Real err[3];
  for (int i = 0; i < 3; ++i) {
    const Index n = 50 << i;
    Real stiff = 0;
    int sweeps = 0;
    const std::vector<Real> g = filtered_step<E>(n, sigma, stiff, sweeps);
    EXPECT_NEAR(stiff, 2.0 * n * n / 0.01, 1e-9 * stiff);  // 2 / dz^2 (interior cells of a column)
    Real sum = 0, e = 0;
    for (Index c = 0; c < n; ++c) {
      const Real z = (c + 0.5) * 0.1 / n;
      EXPECT_GE(g[c], 0.0);
      EXPECT_LE(g[c], 1.0);
      sum += g[c] / n;
      e += std::fabs(g[c] - 0.5 * std::erfc((z - 0.05) / (sigma * std::sqrt(2.0)))) / n;
    }
    EXPECT_NEAR(sum, 0.5, 1e-14);
    err[i] = e;
    std::printf("band filter on %ld cells: %d sweeps, L1 error against the erfc %.3g\n", static_cast<long>(n), sweeps, e);
  }
  EXPECT_LT(err[2], 2e-3);
  EXPECT_GT(err[0] / err[1], 1.8);
  EXPECT_GT(err[1] / err[2], 1.8);
}

namespace {
// The flow model's shear rate in a full wedge (nr radial cells, 12 layers) after one step, along
// the layer nearest z = 0.3 m: the peak, its volume integral over the layer (per radian) and the
// profile at 41 radii from 0.01 to 0.06 m (linear between cell centres).
struct ShearProfile {
  Real peak = 0, integral = 0;
  std::vector<Real> at;
};
template <class E>
ShearProfile channel_shear(Index nr, Real band_sigma) {
  WedgeBinSpec w;
  w.nr = nr;
  w.nz = 12;
  Mesh m = build_mesh(wedge_bin_source(w));
  KinematicOptions o;
  o.band_sigma_m = band_sigma;
  const Real phi = 0.64 * (1 - 1e-3);
  KinematicFlowT<E> flow(m, o, phi, 2.8e-3, std::sin(5.0 * M_PI / 180) / (2 * M_PI));
  CellFieldIn<MemOf<E>> q = full_bin<MemOf<E>>(m, phi);
  flow.update(q);
  flow.build_step_flux(0.5 / flow.bulk_rate(), 0.7);
  flow.update(q);  // the shear rate of the step's fluxes
  auto g = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.shear_rate());
  auto vol = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_volume);
  Real zbest = 1e9;
  for (Index c = 0; c < m.n_owned; ++c)
    if (std::fabs(m.cell_centroid_host(c, 2) - 0.3) < std::fabs(zbest - 0.3)) zbest = m.cell_centroid_host(c, 2);
  ShearProfile p;
  std::vector<std::pair<Real, Real>> rg;
  for (Index c = 0; c < m.n_owned; ++c)
    if (std::fabs(m.cell_centroid_host(c, 2) - zbest) < 1e-9) {
      p.peak = std::max(p.peak, g(c));
      p.integral += g(c) * vol(c);
      rg.emplace_back(std::hypot(m.cell_centroid_host(c, 0), m.cell_centroid_host(c, 1)), g(c));
    }
  std::sort(rg.begin(), rg.end());
  for (int i = 0; i <= 40; ++i) {
    const Real r = 0.01 + 0.05 * i / 40;
    std::size_t k = 0;
    while (k + 2 < rg.size() && rg[k + 1].first < r) ++k;
    const Real t = (r - rg[k].first) / (rg[k + 1].first - rg[k].first);
    p.at.push_back(rg[k].second + t * (rg[k + 1].second - rg[k].second));
  }
  return p;
}
Real mean_abs_difference(const std::vector<Real>& a, const std::vector<Real>& b) {
  Real s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += std::fabs(a[i] - b[i]) / a.size();
  return s;
}
}  // namespace

// In the channel the raw cell shear rate peaks at the channel edge, where the velocity jumps over
// one cell, so the peak grows by ~1.5x with each radial refinement while the integral across the
// edge (the jump) stays. With the 2-diameter band the profile converges (successive mean
// differences shrink by >= 1.5x) and the volume integral is the raw one (the sweeps keep it):
// a physical band, not a mesh artefact.
TYPED_TEST(BulkFlow, ChannelShearRateConvergesWithTheBand) {
  using E = TypeParam;
  const Real sigma = 2.0 * 3.9e-3;
  ShearProfile band[3], raw[3];
  for (int i = 0; i < 3; ++i) {
    band[i] = channel_shear<E>(22 << i, sigma);
    raw[i] = channel_shear<E>(22 << i, 0.0);
    std::printf("nr %d: band peak %.2f 1/s, raw peak %.2f 1/s, layer integrals %.6g / %.6g\n", 22 << i, band[i].peak,
                raw[i].peak, band[i].integral, raw[i].integral);
    EXPECT_NEAR(band[i].integral, raw[i].integral, 1e-10 * raw[i].integral);  // round-off of the sweeps
  }
  const Real db1 = mean_abs_difference(band[0].at, band[1].at), db2 = mean_abs_difference(band[1].at, band[2].at);
  const Real dr1 = mean_abs_difference(raw[0].at, raw[1].at), dr2 = mean_abs_difference(raw[1].at, raw[2].at);
  std::printf("successive mean differences: band %.3f, %.3f 1/s; raw %.3f, %.3f 1/s\n", db1, db2, dr1, dr2);
  EXPECT_GT(raw[1].peak / raw[0].peak, 1.4);  // the artefact the band removes
  EXPECT_GT(raw[2].peak / raw[1].peak, 1.4);
  EXPECT_GT(db1 / db2, 1.5);
  EXPECT_LT(std::fabs(band[2].peak - band[1].peak), 0.1 * band[2].peak);
}
