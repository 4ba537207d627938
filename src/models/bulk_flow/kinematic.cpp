// SPDX-License-Identifier: BSD-3-Clause
// Kinematic bulk flow: case options, Beverloo rate, the channel columns above the orifice, and
// the per-step pipeline phi -> free surface -> surface rates -> budgets -> channel flux.
#include "models/bulk_flow/kinematic.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "core/byte_buffer.hpp"
#include "core/constants.hpp"
#include "core/error.hpp"

namespace granflow {

Real beverloo_volume_rate(Real C, Real k, Real D0, Real d, Real g) {
  const Real e = D0 - k * d;
  if (!(e > 0)) throw std::domain_error("Beverloo: orifice diameter must exceed k d");
  return C * std::sqrt(g) * std::pow(e, 2.5);
}

Real jenike_conical_mass_flow_limit_deg(Real delta_deg, Real phi_w_deg) {
  if (!(delta_deg >= 20.0 && delta_deg <= 70.0))
    throw std::domain_error("Jenike mass-flow limit: effective friction angle must be in [20, 70] deg");
  const Real sd = std::sin(deg_to_rad(delta_deg));
  return 90.0 - 0.5 * rad_to_deg(std::acos((1.0 - sd) / (2.0 * sd))) - phi_w_deg;
}

KinematicOptions read_kinematic_options(const CaseNode& b, Real d_mean, Real repose_deg) {
  KinematicOptions o;
  o.repose_deg = repose_deg;
  // B = 2.5 mean particle diameters by default (Nedderman 1992: B ~ 2-3 d) [est].
  o.B0_m = b.number("B_m", 2.5 * d_mean, Range::positive());
  o.nt_profile = b.choice("channel_profile", "nedderman_tuzun", {"nedderman_tuzun", "plug"}) == "nedderman_tuzun";
  // Surface flow on a heap runs at ~0.1-1 m/s in a layer of ~10 d (GDR MiDi 2004) [est]; the
  // defaults keep the crater at the angle of repose while it feeds the channel at the outlet rate.
  o.surface.avalanche_speed = b.number("avalanche_speed_m_s", 3.0, Range::positive());
  o.surface.layer_m = b.number("avalanche_layer_m", 0.04, Range::positive());
  o.surface.restore = b.number("avalanche_restore_share", 1.0, Range{0.0, 1.0, true, false});
  o.surface.relax_tan = b.number("avalanche_relax_tan", 0.05, Range{0.0, 10.0, true, false});
  o.surface.settle_speed = b.number("settling_speed_m_s", 1.0, Range::positive());
  o.surface.tan_repose = std::tan(deg_to_rad(repose_deg));
  o.outlet_patch = b.string("outlet_patch", "orifice");
  o.top_patch = b.string("top_patch", "top");
  o.band_sigma_m = b.number("shear_band_d", 2.0, Range::between(0.0, 20.0)) * d_mean;
  return o;
}

namespace {
template <class M>
ScalarFieldIn<M> zeros_in(const char* label, Index n) {
  return ScalarFieldIn<M>(std::string("granflow::kinematic::") + label, n);
}
}  // namespace

ColumnTopology build_column_topology(const Mesh& mesh, const KinematicOptions& opt, Real sector) {
  ColumnTopology topo;
  const Index nc = mesh.n_owned;
  if (mesh.n_local != nc) throw Error("build_column_topology: needs the whole mesh, not a rank's piece");
  const Patch* out = mesh.find_patch(opt.outlet_patch);
  if (!out || out->size() == 0)
    throw InputError("bulk_flow.outlet_patch: the mesh has no (non-empty) patch '" + opt.outlet_patch + "'");
  ScalarField z_bot("granflow::kinematic::topo_z_bot", nc), z_top("granflow::kinematic::topo_z_top", nc);
  IndexView up("granflow::kinematic::topo_up", nc), down("granflow::kinematic::topo_down", nc);
  kernels::column_geometry(ExecSpace(), mesh.views(), z_bot, z_top, up, down);

  // Channel columns: from each outlet face's cell up the column via `up`.
  auto hfa = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.face_area);
  auto hfx = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.face_centroid);
  const Real r_o2 = [&] {
    Real area = 0;
    for (Index f = out->face_begin; f < out->face_end; ++f) area += hfa(f);
    return area / (kPi * sector);
  }();
  auto hup = Kokkos::create_mirror_view_and_copy(HostMemSpace(), up);
  auto hdown = Kokkos::create_mirror_view_and_copy(HostMemSpace(), down);
  auto hfc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.face_cells);
  auto hoff = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.cell_face_offsets);
  auto hcf = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.cell_faces);
  std::vector<int> ccell(nc, 0);
  for (Index f = out->face_begin; f < out->face_end; ++f) {
    Index c = hfc(f, 0);
    if (ccell[c]) throw InputError("bulk_flow: cell " + std::to_string(c) + " has more than one outlet face");
    const Real x = hfx(f, 0), y = hfx(f, 1);
    const Real wf = hfa(f) * (opt.nt_profile ? std::exp(-(x * x + y * y) / r_o2) : 1.0);
    topo.outlet_faces.push_back(f);
    topo.outlet_weight.push_back(wf);
    topo.weight_sum += wf;
    for (; c >= 0; c = hup(c)) {
      if (ccell[c])
        throw InputError("bulk_flow: the channel columns above the orifice overlap at cell " + std::to_string(c) +
                         ": the kinematic model needs a layered bin mesh (cells stacked in columns along z, as the "
                         "generators and an extruded or transfinite Gmsh mesh make them), not tetrahedra");
      ccell[c] = 1;
    }
  }
  // All columns (for the free surface): from every cell without a cell below, upwards.
  std::vector<Index> aoff{0}, acells;
  std::vector<Index>& col_of = topo.column_of_cell;
  col_of.assign(nc, -1);
  for (Index c0 = 0; c0 < nc; ++c0) {
    if (hdown(c0) >= 0) continue;
    const Index k = static_cast<Index>(topo.bottom_cell.size());
    topo.bottom_cell.push_back(c0);
    for (Index c = c0; c >= 0 && col_of[c] < 0; c = hup(c)) {
      col_of[c] = k;
      acells.push_back(c);
    }
    aoff.push_back(static_cast<Index>(acells.size()));
  }
  for (Index c = 0; c < nc; ++c)
    if (col_of[c] < 0) throw InputError("bulk_flow: the bin mesh is not a layered bin mesh (cell " + std::to_string(c) +
                                        " belongs to no vertical column of cells)");
  // Column tree for the repose envelope: each column's parent is its side neighbour column
  // nearest the channel (horizontal distance from the bottom cells' centroids to the nearest
  // channel column), provided that is nearer than itself; inside the channel the parent is the
  // neighbour channel column nearest the axis, and the axis columns are the roots.
  const Index na = topo.columns();
  auto hcc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.cell_centroid);
  auto hfn = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.face_normal);
  std::vector<Real> cx(na), cy(na), dch(na, 1e300);
  std::vector<char>& is_ch = topo.channel;
  is_ch.assign(na, 0);
  for (Index k = 0; k < na; ++k) {
    const Index b = acells[aoff[k]];
    cx[k] = hcc(b, 0);
    cy[k] = hcc(b, 1);
    for (Index i = aoff[k]; i < aoff[k + 1]; ++i)
      if (ccell[acells[i]]) is_ch[k] = 1;
  }
  std::vector<Index> chans;
  for (Index k = 0; k < na; ++k)
    if (is_ch[k]) chans.push_back(k);
  for (Index k = 0; k < na; ++k) {
    if (is_ch[k]) {
      dch[k] = 0;
      continue;
    }
    for (Index j : chans) dch[k] = std::min(dch[k], std::hypot(cx[k] - cx[j], cy[k] - cy[j]));
  }
  // Inside the channel the tree continues towards the axis (key -1/(1 + r) < 0 < d outside),
  // with a zero slope: flowing material has no angle of repose, so a channel column fed from
  // the crater passes what stands above its inner neighbour on to it.
  std::vector<Real> key(na);
  for (Index k = 0; k < na; ++k) key[k] = is_ch[k] ? -1.0 / (1.0 + std::hypot(cx[k], cy[k])) : dch[k];
  std::vector<Index>& col_parent = topo.parent;
  col_parent.assign(na, -1);
  for (Index c = 0; c < nc; ++c) {
    const Index k = col_of[c];
    for (Index j = hoff(c); j < hoff(c + 1); ++j) {
      const Index f = hcf(j);
      if (std::fabs(hfn(f, 2)) >= opt.surface.lateral_nz) continue;
      const Index nb = hfc(f, 0) == c ? hfc(f, 1) : hfc(f, 0);
      if (nb < 0) continue;
      const Index kn = col_of[nb];
      if (kn == k || !(key[kn] < key[k] - 1e-12) || (is_ch[k] && !is_ch[kn])) continue;
      const Index p = col_parent[k];
      if (p < 0 || key[kn] < key[p] || (key[kn] == key[p] && kn < p)) col_parent[k] = kn;
    }
  }
  topo.parent_slope.assign(na, opt.surface.tan_repose);
  for (Index k = 0; k < na; ++k)
    if (is_ch[k]) topo.parent_slope[k] = 0.0;
  std::vector<Index> depth(na, -1);
  Index maxd = 0;
  for (Index k = 0; k < na; ++k) {
    std::vector<Index> path;
    Index x = k;
    while (x >= 0 && depth[x] < 0) {
      path.push_back(x);
      x = col_parent[x];
    }
    Index d = x >= 0 ? depth[x] : -1;
    for (auto it = path.rbegin(); it != path.rend(); ++it) depth[*it] = ++d;
    maxd = std::max(maxd, d);
  }
  topo.level_offsets.push_back(0);
  for (Index L = 0; L <= maxd; ++L) {
    for (Index k = 0; k < na; ++k)
      if (depth[k] == L) topo.level_columns.push_back(k);
    topo.level_offsets.push_back(static_cast<Index>(topo.level_columns.size()));
  }
  topo.parent_distance.assign(na, 0.0);
  for (Index k = 0; k < na; ++k)
    if (col_parent[k] >= 0)
      topo.parent_distance[k] = std::hypot(cx[k] - cx[col_parent[k]], cy[k] - cy[col_parent[k]]);
  return topo;
}

std::string ColumnTopology::pack() const {
  ByteWriter w;
  w.vec(bottom_cell);
  w.vec(parent);
  w.vec(parent_distance);
  w.vec(parent_slope);
  w.vec(level_offsets);
  w.vec(level_columns);
  w.vec(outlet_faces);
  w.vec(outlet_weight);
  w.raw(weight_sum);
  return w.out;
}

ColumnTopology ColumnTopology::unpack(const std::string& bytes) {
  ByteReader r{bytes, "column topology"};
  ColumnTopology t;
  t.bottom_cell = r.vec<Index>();
  t.parent = r.vec<Index>();
  t.parent_distance = r.vec<Real>();
  t.parent_slope = r.vec<Real>();
  t.level_offsets = r.vec<Index>();
  t.level_columns = r.vec<Index>();
  t.outlet_faces = r.vec<Index>();
  t.outlet_weight = r.vec<Real>();
  t.weight_sum = r.raw<Real>();
  if (!r.done()) throw Error("column topology: trailing bytes");
  return t;
}

std::vector<int> column_partition(const Mesh& whole, const ColumnTopology& topo, int nparts, PartitionMethod method) {
  // The channel columns carry kernels of their own: the channel flux runs up each of them, the
  // cell velocity and the divergence check work on their cells. Their cells are balanced as a
  // second constraint, so that the channel is split over the ranks instead of landing on one,
  // which would then work through those kernels alone.
  if (topo.channel.size() != static_cast<std::size_t>(topo.columns()))
    throw Error("column_partition: the topology has no channel flags (built on another rank?)");
  std::vector<Index> channel_cells(static_cast<std::size_t>(topo.columns()), 0);
  Index n_channel = 0;
  for (char ch : topo.channel) n_channel += ch;
  for (Index k : topo.column_of_cell)
    if (topo.channel[k]) ++channel_cells[k];
  // A channel of a few columns (a wedge's one or two) cannot be shared out: cells alone then.
  if (n_channel < 4 * nparts) channel_cells.clear();
  return partition_groups(whole, topo.column_of_cell, topo.columns(), nparts, method, channel_cells);
}

template <class E>
KinematicFlowT<E>::KinematicFlowT(const Mesh& mesh, KinematicOptions opt, Real phi_flow, Real Q_full, Real sector)
    : mesh_(mesh), mv_(mesh.template views_in<M>()), opt_(std::move(opt)) {
  Q_mesh_ = Q_full * sector;
  setup(build_column_topology(mesh, opt_, sector), phi_flow);
}

template <class E>
KinematicFlowT<E>::KinematicFlowT(const Mesh& mesh, KinematicOptions opt, Real phi_flow, Real Q_full, Real sector,
                             const ColumnTopology& topo, FlowParallel par)
    : mesh_(mesh), mv_(mesh.template views_in<M>()), par_(par), opt_(std::move(opt)) {
  if (parallel() && (!par_.halo || !par_.dec)) throw Error("KinematicFlow: a decomposed run needs its halo and decomposition");
  Q_mesh_ = Q_full * sector;
  setup(topo, phi_flow);
}

template <class E>
void KinematicFlowT<E>::setup(const ColumnTopology& topo, Real phi_flow) {
  th_.phi_flow = phi_flow;
  th_.phi_full = phi_flow * (1.0 - 1e-6);
  th_.phi_min = 1e-9 * phi_flow;
  const Mesh& mesh = mesh_;
  const Index nc = mesh.n_local, no = mesh.n_owned, nf = mesh.n_faces;
  const Patch* out = mesh.find_patch(opt_.outlet_patch);
  if (!out) throw InputError("bulk_flow.outlet_patch: the mesh has no patch '" + opt_.outlet_patch + "'");
  auto gid_cell = [&](Index c) { return par_.dec ? par_.dec->cell_gid[c] : c; };
  auto gid_face = [&](Index f) { return par_.dec ? par_.dec->face_gid[f] : f; };

  E exec;
  Js_ = zeros_in<M>("surface_rate", nf);
  Jc_ = zeros_in<M>("channel_rate", nf);
  vmax_ = zeros_in<M>("avalanche_volume_cap", nf);
  Ub_ = zeros_in<M>("packed_flux", nf);
  UT_ = zeros_in<M>("transport_flux", nf);
  phi_ = zeros_in<M>("phi", nc);
  gdot_ = zeros_in<M>("shear_rate", nc);
  gdot_next_ = zeros_in<M>("shear_rate_next", nc);
  e_ = zeros_in<M>("column_surface", nc);
  z_bot_ = zeros_in<M>("z_bot", nc);
  z_top_ = zeros_in<M>("z_top", nc);
  lambda_ = zeros_in<M>("outflow_cap", nc);
  mu_ = zeros_in<M>("inflow_cap", nc);
  jdown_ = zeros_in<M>("channel_down", nc);
  pass_ = zeros_in<M>("passed_on", nc);
  cell_rate_ = zeros_in<M>("channel_cell_rate", nc);
  up_ = IndexViewIn<M>("granflow::kinematic::up", nc);
  down_ = IndexViewIn<M>("granflow::kinematic::down", nc);
  ptr_ = IndexViewIn<M>("granflow::kinematic::ptr", nc);
  tmp_ = IndexViewIn<M>("granflow::kinematic::tmp", nc);
  u_ = VecFieldIn<M>("granflow::kinematic::cell_velocity", nc);
  u_next_ = VecFieldIn<M>("granflow::kinematic::cell_velocity_next", nc);
  state_ = Kokkos::View<int*, Layout, M>("granflow::kinematic::state", nc);
  chan_cell_ = Kokkos::View<int*, Layout, M>("granflow::kinematic::channel_cell", nc);
  chan_face_ = Kokkos::View<int*, Layout, M>("granflow::kinematic::channel_face", nf);
  // A ghost holds only its faces shared with owned cells: its vertical extent comes from its owner.
  kernels::column_geometry(exec, mv_, z_bot_, z_top_, up_, down_);
  refresh(z_bot_);
  refresh(z_top_);

  // This rank's channel columns: from each of its outlet faces' cell up the column via `up`
  // (owned throughout: the partition keeps columns whole), with the face's share of the rate.
  auto hup = Kokkos::create_mirror_view_and_copy(HostMemSpace(), up_);
  auto hdown = Kokkos::create_mirror_view_and_copy(HostMemSpace(), down_);
  auto hfc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.face_cells);
  auto hoff = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.cell_face_offsets);
  auto hcf = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.cell_faces);
  std::vector<Index> off{0}, cells, faces;
  std::vector<Real> qcol;
  std::vector<int> ccell(nc, 0), cface(nf, 0);
  std::vector<Real> crate(nc, 0.0);
  for (Index f = out->face_begin; f < out->face_end; ++f) {
    const Index g = gid_face(f);
    const auto it = std::lower_bound(topo.outlet_faces.begin(), topo.outlet_faces.end(), g);
    if (it == topo.outlet_faces.end() || *it != g) throw Error("KinematicFlow: outlet face not in the column topology");
    const Real wf = topo.outlet_weight[static_cast<std::size_t>(it - topo.outlet_faces.begin())];
    const Real q = Q_mesh_ * phi_flow * wf / topo.weight_sum;
    qcol.push_back(q);
    Index c = hfc(f, 0);
    Index face = f;
    while (c >= 0) {
      if (c >= no) throw Error("KinematicFlow: a channel column crosses ranks (the partition must keep columns whole)");
      if (ccell[c]) throw InputError("bulk_flow: the channel columns above the orifice overlap at cell " + std::to_string(gid_cell(c)));
      ccell[c] = 1;
      crate[c] = q;
      cells.push_back(c);
      faces.push_back(face);
      cface[face] = 1;
      const Index u = hup(c);
      face = -1;
      if (u >= 0)
        for (Index j = hoff(c); j < hoff(c + 1); ++j) {
          const Index gf = hcf(j);
          if ((hfc(gf, 0) == c && hfc(gf, 1) == u) || (hfc(gf, 1) == c && hfc(gf, 0) == u)) face = gf;
        }
      c = u;
    }
    off.push_back(static_cast<Index>(cells.size()));
  }
  // This rank's columns, walked as on the whole mesh (a walk stops at a cell of an earlier
  // column, which on a piece may be a ghost), numbered by their bottom cell in the topology.
  std::vector<Index> aoff{0}, acells;
  std::vector<double> col_of(nc, -1.0);
  col_gid_host_.clear();
  for (Index c0 = 0; c0 < no; ++c0) {
    if (hdown(c0) >= 0) continue;
    const Index g = gid_cell(c0);
    const auto it = std::lower_bound(topo.bottom_cell.begin(), topo.bottom_cell.end(), g);
    if (it == topo.bottom_cell.end() || *it != g) throw Error("KinematicFlow: a bottom cell is not in the column topology");
    const Index k = static_cast<Index>(it - topo.bottom_cell.begin());
    col_gid_host_.push_back(k);
    for (Index c = c0; c >= 0 && c < no && col_of[c] < 0; c = hup(c)) {
      col_of[c] = static_cast<double>(k);
      acells.push_back(c);
    }
    aoff.push_back(static_cast<Index>(acells.size()));
  }
  for (Index c = 0; c < no; ++c)
    if (col_of[c] < 0) throw InputError("bulk_flow: the bin mesh is not layered (cell " + std::to_string(gid_cell(c)) +
                                        " belongs to no vertical column of cells)");
  // Ghosts' columns and channel flags from their owners.
  {
    ScalarFieldIn<M> a = zeros_in<M>("exchange_column", nc), b = zeros_in<M>("exchange_channel", nc);
    auto ha = Kokkos::create_mirror_view(a);
    auto hb = Kokkos::create_mirror_view(b);
    for (Index c = 0; c < nc; ++c) {
      ha(c) = col_of[c];
      hb(c) = ccell[c];
    }
    Kokkos::deep_copy(a, ha);
    Kokkos::deep_copy(b, hb);
    refresh(a);
    refresh(b);
    Kokkos::deep_copy(ha, a);
    Kokkos::deep_copy(hb, b);
    for (Index c = no; c < nc; ++c) {
      col_of[c] = ha(c);
      ccell[c] = hb(c) != 0.0 ? 1 : 0;
    }
  }
  last_.channel_columns = static_cast<Index>(topo.outlet_faces.size());  // over all ranks
  // Shear-band filter: N sweeps of alpha = sigma^2 / (2 N), the fewest that keep every sweep
  // convex on the stiffest cell of the whole mesh (a global max, so every rank sweeps alike).
  if (opt_.band_sigma_m > 0) {
    gdot_tmp_ = zeros_in<M>("shear_rate_band", nc);
    band_w_ = zeros_in<M>("shear_band_weight", nf);
    kernels::shear_band_weights(exec, mv_, band_w_);
    Real stiff = kernels::shear_band_stiffness(exec, mv_, band_w_);
    if (parallel()) stiff = par_.comm->max(stiff);
    const Real tau = 0.5 * opt_.band_sigma_m * opt_.band_sigma_m;
    last_.band_sweeps = std::max(1, static_cast<int>(std::ceil(tau * stiff)));
    band_alpha_ = tau / last_.band_sweeps;
  }
  // Host vector -> new device View of the same element type (Index or Real).
  auto to_device = [](const char* l, const auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    Kokkos::View<T*, Layout, M> d(std::string("granflow::kinematic::") + l, v.size());
    auto h = Kokkos::create_mirror_view(d);
    for (std::size_t i = 0; i < v.size(); ++i) h(i) = v[i];
    Kokkos::deep_copy(d, h);
    return d;
  };
  std::vector<Index> col_of_i(nc);
  for (Index c = 0; c < nc; ++c) col_of_i[c] = static_cast<Index>(col_of[c]);
  col_off_ = to_device("col_off", off);
  all_off_ = to_device("all_col_off", aoff);
  all_cells_ = to_device("all_col_cells", acells);
  col_cells_ = to_device("col_cells", cells);
  col_face_ = to_device("col_face", faces);
  col_gid_ = to_device("col_gid", col_gid_host_);
  col_of_cell_ = to_device("col_of_cell", col_of_i);
  col_parent_ = to_device("col_parent", topo.parent);
  lvl_cols_ = to_device("level_columns", topo.level_columns);
  lvl_off_ = to_device("level_offsets", topo.level_offsets);
  col_rate_ = to_device("col_rate", qcol);
  col_dist_ = to_device("col_parent_distance", topo.parent_distance);
  col_tan_ = to_device("col_parent_slope", topo.parent_slope);
  env_ = zeros_in<M>("repose_envelope", topo.parent.size());
  col_height_ = zeros_in<M>("column_height", topo.parent.size());
  // Under MPI the own columns' heights go to every rank in rank order; gather_order_ says where.
  if (parallel()) {
    own_height_ = zeros_in<M>("own_column_height", col_gid_host_.size());
    std::vector<double> mine(col_gid_host_.begin(), col_gid_host_.end());
    const std::vector<double> all = par_.comm->allgatherv(mine);
    if (all.size() != topo.bottom_cell.size()) throw Error("KinematicFlow: the ranks' columns do not cover the mesh");
    gather_order_.assign(all.size(), 0);
    for (std::size_t i = 0; i < all.size(); ++i) gather_order_[i] = static_cast<Index>(all[i]);
  } else {
    if (col_gid_host_.size() != topo.bottom_cell.size()) throw Error("KinematicFlow: the columns do not cover the mesh");
    own_height_ = col_height_;
  }
  {
    auto hc = Kokkos::create_mirror_view(chan_cell_);
    auto hr = Kokkos::create_mirror_view(cell_rate_);
    for (Index c = 0; c < nc; ++c) {
      hc(c) = ccell[c];
      hr(c) = crate[c];
    }
    Kokkos::deep_copy(chan_cell_, hc);
    Kokkos::deep_copy(cell_rate_, hr);
    auto hf = Kokkos::create_mirror_view(chan_face_);
    for (Index f = 0; f < nf; ++f) hf(f) = cface[f];
    Kokkos::deep_copy(chan_face_, hf);
  }
}

template <class E>
std::size_t KinematicFlowT<E>::device_bytes() const {
  return sizeof(Real) * (Js_.span() * 5 + phi_.span() * 11 + u_.span() * 2 + col_dist_.span() * 4 +
                         gdot_tmp_.span() + band_w_.span() + (parallel() ? own_height_.span() : 0)) +
         sizeof(Index) * (up_.span() * 4 + col_cells_.span() * 2 + col_of_cell_.span() + col_parent_.span() +
                          lvl_cols_.span() + lvl_off_.span() + all_cells_.span() + col_gid_.span()) +
         sizeof(int) * (2 * state_.span() + chan_face_.span());
}

namespace {
// The flow state as a floating cell field (checkpoints carry cell fields as doubles), and back.
template <class E>
ScalarFieldIn<MemOf<E>> state_as_real(const Kokkos::View<int*, Layout, MemOf<E>>& st) {
  ScalarFieldIn<MemOf<E>> r(Kokkos::view_alloc(std::string("granflow::kinematic::state_real"), Kokkos::WithoutInitializing),
                st.extent(0));
  Kokkos::parallel_for(
      GF_LABEL("kinematic_state_to_real"), Kokkos::RangePolicy<E>(0, static_cast<Index>(st.extent(0))),
      KOKKOS_LAMBDA(const Index c) { r(c) = static_cast<Real>(st(c)); });
  return r;
}
template <class E>
void state_from_real(const ScalarFieldIn<MemOf<E>>& r, const Kokkos::View<int*, Layout, MemOf<E>>& st) {
  Kokkos::parallel_for(
      GF_LABEL("kinematic_state_from_real"), Kokkos::RangePolicy<E>(0, static_cast<Index>(st.extent(0))),
      KOKKOS_LAMBDA(const Index c) { st(c) = static_cast<int>(r(c)); });
}
// rate / phi_flow on every face (a new View).
template <class E>
ScalarFieldIn<MemOf<E>> packed(const char* label, const ConstScalarFieldIn<MemOf<E>>& rate, const Real phi_flow) {
  ScalarFieldIn<MemOf<E>> r(Kokkos::view_alloc(std::string("granflow::kinematic::") + label, Kokkos::WithoutInitializing),
                rate.extent(0));
  Kokkos::parallel_for(
      GF_LABEL("kinematic_packed_rate"), Kokkos::RangePolicy<E>(0, static_cast<Index>(rate.extent(0))),
      KOKKOS_LAMBDA(const Index f) { r(f) = rate(f) / phi_flow; });
  return r;
}
// Ghost cells' free surface from their columns' heights (owned cells have it from column_height).
template <class E>
void ghost_surface(const Index begin, const Index end, const ConstIndexViewIn<MemOf<E>>& col_of_cell, const ConstScalarFieldIn<MemOf<E>>& h,
                   const ScalarFieldIn<MemOf<E>>& e) {
  Kokkos::parallel_for(
      GF_LABEL("kinematic_ghost_surface"), Kokkos::RangePolicy<E>(begin, end),
      KOKKOS_LAMBDA(const Index c) { e(c) = h(col_of_cell(c)); });
}
}  // namespace

template <class E>
ScalarFieldIn<MemOf<E>> KinematicFlowT<E>::kinematic_flux() const { return packed<E>("kinematic_flux", Jc_, th_.phi_flow); }
template <class E>
ScalarFieldIn<MemOf<E>> KinematicFlowT<E>::surface_flux() const { return packed<E>("surface_flux", Js_, th_.phi_flow); }

template <class E>
void KinematicFlowT<E>::visit(StateArchive& a) {
  a("dt_prev", dt_prev_);
  const bool decomposed = par_.comm && par_.dec;
  const Decomposition* dec = decomposed ? par_.dec : nullptr;
  const Comm* comm = decomposed ? par_.comm : nullptr;
  a.cells("velocity", u_next_, dec, comm);
  a.cells("shear_rate", gdot_next_, dec, comm);
  a.cells("passed_on", pass_, dec, comm);
  // The cell states are small integers, stored as a real cell field.
  if (a.saving()) {
    a.cells("state", state_as_real<E>(state_), dec, comm);
  } else {
    ScalarFieldIn<M> st = zeros_in<M>("state_restore", state_.extent(0));
    a.cells("state", st, dec, comm);
    state_from_real<E>(st, state_);
  }
}

template <class E>
FlowStats KinematicFlowT<E>::update(const ConstCellFieldIn<M>& q) {
  E exec;
  kernels::cell_phi_field(exec, mesh_.n_local, q, phi_);
  kernels::column_height(exec, th_, all_off_, all_cells_, phi_, z_bot_, z_top_, own_height_, e_);
  if (parallel()) {
    // Every rank needs every column's height for the envelope (tree paths cross ranks): one
    // allgather of the own columns' heights, placed by the global column order.
    auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), own_height_);
    const std::vector<double> all = par_.comm->allgatherv(std::vector<double>(h.data(), h.data() + h.extent(0)));
    auto hc = Kokkos::create_mirror_view(col_height_);
    for (std::size_t i = 0; i < all.size(); ++i) hc(gather_order_[i]) = all[i];
    Kokkos::deep_copy(col_height_, hc);
    ghost_surface<E>(mesh_.n_owned, mesh_.n_local, col_of_cell_, col_height_, e_);
  }
  kernels::repose_envelope(exec, col_tan_, lvl_off_, lvl_cols_, col_parent_, col_dist_, col_height_, env_);
  kernels::surface_rates(exec, mv_, th_, opt_.surface, phi_, e_, z_bot_, z_top_, up_, chan_face_, chan_cell_, pass_,
                          dt_prev_, col_of_cell_, col_parent_, env_, Js_, vmax_);
  rate_max_ = kernels::desired_rate_max(exec, mv_, th_, Js_, cell_rate_, opt_.surface.lateral_nz);
  if (parallel()) rate_max_ = par_.comm->max(rate_max_);
  // Velocity and shear rate of the material as it moved in the last step (made at its end).
  Kokkos::deep_copy(exec, u_, u_next_);
  Kokkos::deep_copy(exec, gdot_, gdot_next_);
  return last_;
}

template <class E>
void KinematicFlowT<E>::build_step_flux(Real dt, Real theta) {
  E exec;
  // Budgets: a ghost's give and take factors come from its owner (they sum over all its faces).
  kernels::surface_slope_cap(exec, mv_, dt, vmax_, Js_);
  kernels::surface_give_factor(exec, mv_, dt, theta, phi_, chan_cell_, Js_, lambda_);
  refresh(lambda_);
  kernels::surface_take_factor(exec, mv_, th_, dt, phi_, chan_cell_, Js_, lambda_, mu_);
  refresh(mu_);
  kernels::surface_apply_factors(exec, mv_, lambda_, mu_, Js_);
  kernels::channel_flux(exec, mv_, th_, dt, theta, col_off_, col_cells_, col_face_, col_rate_, phi_, Js_, Jc_, jdown_);
  kernels::combine_flux(exec, mv_, th_, phi_, Js_, Jc_, jdown_, chan_cell_, UT_, Ub_, state_, pass_);
  refresh(pass_);
  dt_prev_ = dt;
  last_.max_divergence = kernels::max_full_divergence(exec, mv_, th_, Ub_, phi_, chan_cell_, up_);
  auto s = state_;
  Index nfl = 0, ns = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("kinematic_count"), Kokkos::RangePolicy<E>(0, mesh_.n_owned),
      KOKKOS_LAMBDA(const Index c, Index& a, Index& b) {
        a += s(c) > 0 ? 1 : 0;
        b += s(c) == 2 ? 1 : 0;
      },
      nfl, ns);
  if (parallel()) {
    last_.max_divergence = par_.comm->max(last_.max_divergence);
    const auto n = par_.comm->sum_ordered(std::vector<double>{static_cast<double>(nfl), static_cast<double>(ns)});
    nfl = static_cast<Index>(n[0]);
    ns = static_cast<Index>(n[1]);
  }
  last_.flowing_cells = nfl;
  last_.surface_cells = ns;
  // Velocity and shear rate of this step's fluxes, for the next update() (ghosts from owners).
  kernels::cell_velocity(exec, mv_, Ub_, state_, u_next_);
  refresh(u_next_);
  kernels::shear_rate(exec, mv_, u_next_, Js_, th_.phi_flow, opt_.surface.lateral_nz, opt_.surface.layer_m, gdot_next_);
  refresh(gdot_next_);
  for (int k = 0; k < last_.band_sweeps; ++k) {
    kernels::shear_band_sweep(exec, mv_, th_, band_alpha_, band_w_, phi_, gdot_next_, gdot_tmp_);
    refresh(gdot_tmp_);
    std::swap(gdot_next_, gdot_tmp_);
  }
}

#define GRANFLOW_KINEMATIC_INSTANTIATE(S) template class KinematicFlowT<S>;
GRANFLOW_FOR_EACH_EXEC_SPACE(GRANFLOW_KINEMATIC_INSTANTIATE)
#undef GRANFLOW_KINEMATIC_INSTANTIATE

}  // namespace granflow
