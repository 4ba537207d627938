// Kinematic bulk flow: case options, Beverloo rate, the channel columns above the orifice, and
// the per-step pipeline phi -> free surface -> surface rates -> budgets -> channel flux.
#include "models/bulk_flow/kinematic.hpp"

#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <vector>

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
  const Real sd = std::sin(delta_deg * M_PI / 180.0);
  return 90.0 - 0.5 * std::acos((1.0 - sd) / (2.0 * sd)) * 180.0 / M_PI - phi_w_deg;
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
  o.surface.tan_repose = std::tan(repose_deg * M_PI / 180.0);
  o.outlet_patch = b.string("outlet_patch", "orifice");
  o.top_patch = b.string("top_patch", "top");
  return o;
}

namespace {
ScalarField zeros(const char* label, Index n) { return ScalarField(std::string("granflow::kinematic::") + label, n); }
}  // namespace

KinematicFlow::KinematicFlow(const Mesh& mesh, KinematicOptions opt, Real phi_flow, Real Q_full, Real sector)
    : mesh_(mesh), mv_(mesh.views()), opt_(std::move(opt)) {
  th_.phi_flow = phi_flow;
  th_.phi_full = phi_flow * (1.0 - 1e-6);
  th_.phi_min = 1e-9 * phi_flow;
  const Index nc = mesh.n_local, nf = mesh.n_faces;
  const Patch* out = mesh.find_patch(opt_.outlet_patch);
  if (!out || out->size() == 0)
    throw InputError("bulk_flow.outlet_patch: the mesh has no (non-empty) patch '" + opt_.outlet_patch + "'");
  Q_mesh_ = Q_full * sector;

  ExecSpace exec;
  Js_ = zeros("surface_rate", nf);
  Jc_ = zeros("channel_rate", nf);
  vmax_ = zeros("avalanche_volume_cap", nf);
  Ukin_ = zeros("kinematic_flux", nf);
  Uav_ = zeros("surface_flux", nf);
  Ub_ = zeros("packed_flux", nf);
  UT_ = zeros("transport_flux", nf);
  phi_ = zeros("phi", nc);
  gdot_ = zeros("shear_rate", nc);
  e_ = zeros("column_surface", nc);
  z_bot_ = zeros("z_bot", nc);
  z_top_ = zeros("z_top", nc);
  lambda_ = zeros("outflow_cap", nc);
  mu_ = zeros("inflow_cap", nc);
  jdown_ = zeros("channel_down", nc);
  pass_ = zeros("passed_on", nc);
  cell_rate_ = zeros("channel_cell_rate", nc);
  up_ = IndexView("granflow::kinematic::up", nc);
  down_ = IndexView("granflow::kinematic::down", nc);
  ptr_ = IndexView("granflow::kinematic::ptr", nc);
  tmp_ = IndexView("granflow::kinematic::tmp", nc);
  u_ = VecField("granflow::kinematic::cell_velocity", nc);
  state_ = Kokkos::View<int*, Layout, MemSpace>("granflow::kinematic::state", nc);
  chan_cell_ = Kokkos::View<int*, Layout, MemSpace>("granflow::kinematic::channel_cell", nc);
  chan_face_ = Kokkos::View<int*, Layout, MemSpace>("granflow::kinematic::channel_face", nf);
  kernels::column_geometry(exec, mv_, z_bot_, z_top_, up_, down_);

  // Channel columns (host set-up, once): from each outlet face's cell up the column via `up`.
  auto hfa = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.face_area);
  auto hfx = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.face_centroid);
  const Real r_o2 = [&] {
    Real area = 0;
    for (Index f = out->face_begin; f < out->face_end; ++f) area += hfa(f);
    return area / (M_PI * sector);
  }();
  auto hup = Kokkos::create_mirror_view_and_copy(HostMemSpace(), up_);
  auto hfc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.face_cells);
  auto hoff = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.cell_face_offsets);
  auto hcf = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.cell_faces);
  std::vector<Index> off{0}, cells, faces;
  std::vector<Real> w;
  std::vector<int> ccell(nc, 0), cface(nf, 0);
  std::vector<Real> crate(nc, 0.0);
  Real wsum = 0;
  for (Index f = out->face_begin; f < out->face_end; ++f) {
    Index c = hfc(f, 0);
    if (ccell[c]) throw InputError("bulk_flow: cell " + std::to_string(c) + " has more than one outlet face");
    const Real x = hfx(f, 0), y = hfx(f, 1);
    const Real wf = hfa(f) * (opt_.nt_profile ? std::exp(-(x * x + y * y) / r_o2) : 1.0);
    w.push_back(wf);
    wsum += wf;
    Index face = f;
    while (c >= 0) {
      if (ccell[c]) throw InputError("bulk_flow: the channel columns above the orifice overlap at cell " + std::to_string(c));
      ccell[c] = 1;
      cells.push_back(c);
      faces.push_back(face);
      cface[face] = 1;
      const Index u = hup(c);
      face = -1;
      if (u >= 0)
        for (Index j = hoff(c); j < hoff(c + 1); ++j) {
          const Index g = hcf(j);
          if ((hfc(g, 0) == c && hfc(g, 1) == u) || (hfc(g, 1) == c && hfc(g, 0) == u)) face = g;
        }
      c = u;
    }
    off.push_back(static_cast<Index>(cells.size()));
  }
  // All columns (for the free surface): from every cell without a cell below, upwards.
  std::vector<Index> aoff{0}, acells;
  {
    auto hdown = Kokkos::create_mirror_view_and_copy(HostMemSpace(), down_);
    std::vector<int> seen(nc, 0);
    for (Index c0 = 0; c0 < nc; ++c0) {
      if (hdown(c0) >= 0) continue;
      for (Index c = c0; c >= 0 && !seen[c]; c = hup(c)) {
        seen[c] = 1;
        acells.push_back(c);
      }
      aoff.push_back(static_cast<Index>(acells.size()));
    }
    for (Index c = 0; c < nc; ++c)
      if (!seen[c]) throw InputError("bulk_flow: the bin mesh is not layered (cell " + std::to_string(c) +
                                     " belongs to no vertical column of cells)");
  }
  // Column tree for the repose envelope: each column's parent is its side neighbour column
  // nearest the channel (horizontal distance from the bottom cells' centroids to the nearest
  // channel column), provided that is nearer than itself; inside the channel the parent is the
  // neighbour channel column nearest the axis, and the axis columns are the roots.
  std::vector<Index> col_parent, lvl_off{0}, lvl_cols;
  std::vector<Real> col_dist, col_tan;
  std::vector<Index> col_of(nc, -1);
  {
    const Index na = static_cast<Index>(aoff.size()) - 1;
    auto hcc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.cell_centroid);
    auto hfn = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh.face_normal);
    std::vector<Real> cx(na), cy(na), dch(na, 1e300);
    std::vector<int> is_ch(na, 0);
    for (Index k = 0; k < na; ++k) {
      const Index b = acells[aoff[k]];
      cx[k] = hcc(b, 0);
      cy[k] = hcc(b, 1);
      for (Index i = aoff[k]; i < aoff[k + 1]; ++i) {
        col_of[acells[i]] = k;
        if (ccell[acells[i]]) is_ch[k] = 1;
      }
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
    col_parent.assign(na, -1);
    col_dist.assign(na, 0.0);
    for (Index c = 0; c < nc; ++c) {
      const Index k = col_of[c];
      for (Index j = hoff(c); j < hoff(c + 1); ++j) {
        const Index f = hcf(j);
        if (std::fabs(hfn(f, 2)) >= opt_.surface.lateral_nz) continue;
        const Index nb = hfc(f, 0) == c ? hfc(f, 1) : hfc(f, 0);
        if (nb < 0) continue;
        const Index kn = col_of[nb];
        if (kn == k || !(key[kn] < key[k] - 1e-12) || (is_ch[k] && !is_ch[kn])) continue;
        const Index p = col_parent[k];
        if (p < 0 || key[kn] < key[p] || (key[kn] == key[p] && kn < p)) col_parent[k] = kn;
      }
    }
    col_tan.assign(na, opt_.surface.tan_repose);
    for (Index k = 0; k < na; ++k)
      if (is_ch[k]) col_tan[k] = 0.0;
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
    for (Index L = 0; L <= maxd; ++L) {
      for (Index k = 0; k < na; ++k)
        if (depth[k] == L) lvl_cols.push_back(k);
      lvl_off.push_back(static_cast<Index>(lvl_cols.size()));
    }
    for (Index k = 0; k < na; ++k)
      if (col_parent[k] >= 0)
        col_dist[k] = std::hypot(cx[k] - cx[col_parent[k]], cy[k] - cy[col_parent[k]]);
  }
  const Index ncol = static_cast<Index>(w.size());
  last_.channel_columns = ncol;
  std::vector<Real> qcol(ncol);
  for (Index k = 0; k < ncol; ++k) {
    qcol[k] = Q_mesh_ * phi_flow * w[k] / wsum;
    for (Index i = off[k]; i < off[k + 1]; ++i) crate[cells[i]] = qcol[k];
  }
  // Host vector -> new device View of the same element type (Index or Real).
  auto to_device = [](const char* l, const auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    Kokkos::View<T*, Layout, MemSpace> d(std::string("granflow::kinematic::") + l, v.size());
    auto h = Kokkos::create_mirror_view(d);
    for (std::size_t i = 0; i < v.size(); ++i) h(i) = v[i];
    Kokkos::deep_copy(d, h);
    return d;
  };
  col_off_ = to_device("col_off", off);
  all_off_ = to_device("all_col_off", aoff);
  all_cells_ = to_device("all_col_cells", acells);
  col_cells_ = to_device("col_cells", cells);
  col_face_ = to_device("col_face", faces);
  col_of_cell_ = to_device("col_of_cell", col_of);
  col_parent_ = to_device("col_parent", col_parent);
  lvl_cols_ = to_device("level_columns", lvl_cols);
  lvl_off_ = lvl_off;
  col_rate_ = to_device("col_rate", qcol);
  col_dist_ = to_device("col_parent_distance", col_dist);
  col_tan_ = to_device("col_parent_slope", col_tan);
  env_ = zeros("repose_envelope", col_dist.size());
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

std::size_t KinematicFlow::device_bytes() const {
  return sizeof(Real) * (Js_.span() * 6 + phi_.span() * 10 + u_.span() + col_dist_.span() * 3) +
         sizeof(Index) * (up_.span() * 4 + col_cells_.span() * 2 + col_of_cell_.span() + col_parent_.span() +
                          lvl_cols_.span() + all_cells_.span()) +
         sizeof(int) * (2 * state_.span() + chan_face_.span());
}

void KinematicFlow::save(CheckpointState& s, const std::string& prefix) const {
  s.put(prefix + "dt_prev", dt_prev_);
  s.put_view(prefix + "packed_flux", Ub_);
  s.put_view(prefix + "surface_flux", Uav_);
  s.put_view(prefix + "passed_on", pass_);
  s.put_view(prefix + "state", state_);
}

void KinematicFlow::restore(const CheckpointState& s, const std::string& prefix) {
  dt_prev_ = s.real(prefix + "dt_prev");
  s.get_view(prefix + "packed_flux", Ub_);
  s.get_view(prefix + "surface_flux", Uav_);
  s.get_view(prefix + "passed_on", pass_);
  s.get_view(prefix + "state", state_);
}

FlowStats KinematicFlow::update(const ConstCellField& q) {
  ExecSpace exec;
  kernels::cell_phi_field(exec, mesh_.n_local, q, phi_);
  kernels::column_height(exec, th_, all_off_, all_cells_, phi_, z_bot_, z_top_, e_);
  kernels::repose_envelope(exec, col_tan_, lvl_off_, lvl_cols_, col_parent_, col_dist_, all_off_,
                           all_cells_, e_, env_);
  kernels::surface_rates(exec, mv_, th_, opt_.surface, phi_, e_, z_bot_, z_top_, up_, chan_face_, chan_cell_, pass_,
                          dt_prev_, col_of_cell_, col_parent_, env_, Js_, vmax_);
  rate_max_ = kernels::desired_rate_max(exec, mv_, th_, Js_, cell_rate_, opt_.surface.lateral_nz);
  // Velocity and shear rate of the material as it moved in the last step.
  kernels::cell_velocity(exec, mv_, Ub_, state_, u_);
  kernels::shear_rate(exec, mv_, u_, Uav_, opt_.surface.lateral_nz, gdot_);
  return last_;
}

void KinematicFlow::build_step_flux(Real dt, Real theta) {
  ExecSpace exec;
  kernels::surface_budgets(exec, mv_, th_, dt, theta, phi_, chan_cell_, vmax_, lambda_, mu_, Js_);
  kernels::channel_flux(exec, mv_, th_, dt, theta, col_off_, col_cells_, col_face_, col_rate_, phi_, Js_, Jc_, jdown_);
  kernels::combine_flux(exec, mv_, th_, phi_, Js_, Jc_, jdown_, chan_cell_, UT_, Ub_, Ukin_, Uav_, state_, pass_);
  dt_prev_ = dt;
  last_.max_divergence = kernels::max_full_divergence(exec, mv_, th_, Ub_, phi_, chan_cell_, up_);
  auto s = state_;
  Index nfl = 0, ns = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("kinematic_count"), CellPolicy(0, mesh_.n_owned),
      KOKKOS_LAMBDA(const Index c, Index& a, Index& b) {
        a += s(c) > 0 ? 1 : 0;
        b += s(c) == 2 ? 1 : 0;
      },
      nfl, ns);
  last_.flowing_cells = nfl;
  last_.surface_cells = ns;
}

}  // namespace granflow
