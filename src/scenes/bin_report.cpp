// SPDX-License-Identifier: BSD-3-Clause
// The bin's results: outlet figures and residue for the summary, the free-surface angle, the
// field files, and the debug aids (GRANFLOW_BIN_DEBUG).
#include "scenes/bin_discharge_scene.hpp"

namespace granflow::bin_scene {

BinDischargeScene::OutletFigures BinDischargeScene::outlet_figures(
    const std::vector<double>& hist_t, const std::vector<std::vector<double>>& hist_out) const {
  const int nk = static_cast<int>(classes_.size());
  const int nh = static_cast<int>(hist_t.size());
  std::vector<double> vout(nh, 0.0);
  for (int i = 0; i < nh; ++i)
    for (int k = 0; k < nk; ++k) vout[i] += hist_out[i][k];
  const double vfinal = vout.back();
  auto time_at = [&](double target) {
    for (int i = 1; i < nh; ++i)
      if (vout[i] >= target) {
        const double a = (target - vout[i - 1]) / std::max(vout[i] - vout[i - 1], 1e-300);
        return hist_t[i - 1] + a * (hist_t[i] - hist_t[i - 1]);
      }
    return hist_t.back();
  };
  auto composition_between = [&](double f0, double f1) {
    const double ta = time_at(f0 * vfinal), tb = time_at(f1 * vfinal);
    auto at = [&](double tt) {
      std::vector<double> o(nk, 0.0);
      for (int i = 1; i < nh; ++i)
        if (hist_t[i] >= tt) {
          const double a = (tt - hist_t[i - 1]) / std::max(hist_t[i] - hist_t[i - 1], 1e-300);
          for (int k = 0; k < nk; ++k) o[k] = hist_out[i - 1][k] + a * (hist_out[i][k] - hist_out[i - 1][k]);
          return o;
        }
      return hist_out.back();
    };
    const auto oa = at(ta), ob = at(tb);
    std::vector<double> c(nk, 0.0);
    double sum = 0;
    for (int k = 0; k < nk; ++k) sum += ob[k] - oa[k];
    for (int k = 0; k < nk; ++k) c[k] = sum > 0 ? (ob[k] - oa[k]) / sum : 0.0;
    return c;
  };
  OutletFigures f;
  f.vfinal = vfinal;
  f.t_discharge = vfinal > 0 ? time_at(0.995 * vfinal) : 0.0;
  f.total = composition_between(0.0, 1.0);
  f.late = composition_between(1.0 - late_fraction_, 1.0);
  f.early = composition_between(0.0, early_fraction_);
  return f;
}



// The stagnant residue and the bin's geometry: retained volume and composition, the repose
// cone and the geometric discharge time of a flat-bottomed bin, the filled volume, the wall
// angle and the expected flow pattern, the surface angle and the channel breakthrough.
void BinDischargeScene::residue_summary(const Residue& res, const RunContext& ctx, Json& s) const {
  const int nk = static_cast<int>(classes_.size());
  const std::vector<double>& vfin = res.class_volumes;
  double stag = 0;
  for (double x : vfin) stag += x;
  Json retained;
  for (int k = 0; k < nk; ++k) retained[classes_[k].name] = stag > 0 ? vfin[k] / stag : 0.0;
  stag /= phi_flow_;
  const double angle = surface_angle(res.q, join_path(ctx.out_dir, "final_surface_profile.csv"));
  s["stagnant_volume_m3"] = stag / geo_.sector;
  s["stagnant_volume_mesh_m3"] = stag;
  s["stagnant_mass_fraction_by_class"] = retained;
  const double tr_ = std::tan(deg_to_rad(repose_deg_));
  const double cone = 2 * kPi * tr_ *
                      (std::pow(geo_.R, 3) / 3 - geo_.r_o * geo_.R * geo_.R / 2 + std::pow(geo_.r_o, 3) / 6);
  if (flat_floor_) {
    // The flat-bottomed bin's geometry: a stagnant cone at the angle of repose from the orifice edge.
    s["repose_cone_volume_m3"] = cone;
    s["bin_volume_m3"] = kPi * geo_.R * geo_.R * fill_.level;
    if (Q_full_ > 0) s["geometric_discharge_time_s"] = (kPi * geo_.R * geo_.R * fill_.level - cone) / Q_full_;
  }
  // Any bin shape: the packed volume filled in at the start (full bin), the share of it left at
  // the end, and the time that volume takes at the outlet rate.
  const double filled = res.initial_volume / phi_flow_;
  s["filled_volume_m3"] = filled / geo_.sector;
  s["stagnant_fraction"] = filled > 0 ? stag / filled : 0.0;
  if (Q_full_ > 0) s["filled_volume_discharge_time_s"] = filled / geo_.sector / Q_full_;  // mu_i: no rate given
  s["wall_half_angle_deg"] = wall_half_angle_deg_;
  s["wall_half_angle_definition"] =
      "largest angle to the vertical of a downward-facing boundary face outside the outlet (90 = flat floor)";
  if (mass_flow_limit_deg_ > -1) {
    s["mass_flow_limit_half_angle_deg"] = mass_flow_limit_deg_;
    s["expected_flow_pattern"] =
        !flat_floor_ && wall_half_angle_deg_ <= mass_flow_limit_deg_ ? "mass_flow" : "funnel_flow";
  }
  s["stagnant_angle_deg"] = angle;
  if (flat_floor_) {
    // Core flow only: in a hopper the cells near the axis are those at the outlet, which drain last.
    s["channel_breakthrough_time_s"] = res.breakthrough;
    s["channel_breakthrough_definition"] = "first time the free surface on the axis is " +
                                            std::to_string(breakthrough_depth_) + " x fill level below its start";
  }
}



// Debug aid (GRANFLOW_BIN_DEBUG): the first cell whose new content is not finite or above the
// packing limit, with the fluxes of its faces.
void BinDischargeScene::debug_report(const CellField& q, const KinematicFlow& flow) const {
  const Mesh& m = *mesh_;
  auto hq = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
  auto UT = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.transport_flux());
  auto Ub = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.kinematic_flux());
  auto Ua = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.surface_flux());
  auto fcs = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.face_cells);
  auto off = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_face_offsets);
  auto cfs = Kokkos::create_mirror_view_and_copy(HostMemSpace(), m.cell_faces);
  auto hs = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.state());
  auto hp = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.phi());
  for (Index c = 0; c < m.n_owned; ++c)
    if (!std::isfinite(hq(c, 0)) || hq(c, 0) + hq(c, 1) > topt_.phi_max * (1 - 1e-6)) {
      spdlog::warn("bad cell {} new q {} {} old phi {} state {}", c, hq(c, 0), hq(c, 1), hp(c), hs(c));
      for (Index j = off(c); j < off(c + 1); ++j) {
        const Index f = cfs(j);
        const Index nb = fcs(f, 0) == c ? fcs(f, 1) : fcs(f, 0);
        spdlog::warn("  face {} nb {} UT {} Ukin {} Uav {} nbphi {} nbstate {}", f, nb, UT(f), Ub(f), Ua(f),
                     nb >= 0 ? hp(nb) : -1, nb >= 0 ? hs(nb) : -1);
      }
      break;
    }
}



// Debug aid: the final state per cell (debug_cells.csv, one rank only).
void BinDischargeScene::debug_dump(const CellField& q, KinematicFlow& flow, const RunContext& ctx) const {
  const Mesh& m = *mesh_;
  flow.update(q);
  auto hp = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.phi());
  auto he = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.column_surface());
  auto hs = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.state());
  auto hc = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.channel_cells());
  auto hg = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.shear_rate());
  auto hq = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
  write_file_atomic(join_path(ctx.out_dir, "debug_cells.csv"), [&](std::ostream& os) {
    os << "cell,r,z,phi,e,state,channel,gdot,c0\n";
    for (Index c = 0; c < m.n_owned; ++c)
      os << c << "," << radius(c) << "," << m.cell_centroid_host(c, 2) << "," << hp(c) << "," << he(c) << ","
         << hs(c) << "," << hc(c) << "," << hg(c) << "," << (hp(c) > 0 ? hq(c, 0) / hp(c) : 0.0) << "\n";
  });
}

void BinDischargeScene::write_fields_impl(FieldWriter& fw, const CellField& q, const BulkFlowModel& flow, double t) const {
  const Mesh& m = *mesh_;
  auto fields = to_host("f", q, m.n_owned, class_names(classes_));
  fields.push_back(to_host("phi", flow.phi(), m.n_owned));
  auto u = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.cell_velocity());
  const char* names[3] = {"u_b_x", "u_b_y", "u_b_z"};
  for (int d = 0; d < 3; ++d) {
    HostField h{names[d], std::vector<double>(m.n_owned)};
    for (Index c = 0; c < m.n_owned; ++c) h.values[c] = u(c, d);
    fields.push_back(h);
  }
  fields.push_back(to_host("gamma_dot", flow.shear_rate(), m.n_owned));
  fields.push_back(to_host("surface_height", flow.column_surface(), m.n_owned));
  if (const ScalarField* p = flow.pressure()) fields.push_back(to_host("p_Pa", *p, m.n_owned));
  auto st = Kokkos::create_mirror_view_and_copy(HostMemSpace(), flow.state());
  HostField fl{"flowing", std::vector<double>(m.n_owned)}, sc{"flow_state", std::vector<double>(m.n_owned)};
  HostField cr{"cell_r", std::vector<double>(m.n_owned)}, cz{"cell_z", std::vector<double>(m.n_owned)};
  // Flowing: moved by the channel or a surface flux (state > 0), which includes every donor of
  // an avalanche or settling flux (a surface flux leaves only a non-empty cell, whose state is 1 or 2).
  for (Index c = 0; c < m.n_owned; ++c) {
    sc.values[c] = st(c);
    fl.values[c] = st(c) > 0 ? 1.0 : 0.0;
    cr.values[c] = radius(c);
    cz.values[c] = m.cell_centroid_host(c, 2);
  }
  fields.insert(fields.end(), {fl, sc, cr, cz});
  fw.write(t, fields);  // collective
}

void BinDischargeScene::debug_check(const KinematicFlow& flow) const {
  auto chk = [&](const char* n, const ScalarField& v) {
    auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), v);
    for (std::size_t i = 0; i < h.extent(0); ++i)
      if (!std::isfinite(h(i))) {
        spdlog::warn("debug: {}({}) = {}", n, i, h(i));
        return;
      }
  };
  chk("UT", flow.transport_flux());
  chk("Ukin", flow.kinematic_flux());
  chk("Uav", flow.surface_flux());
  chk("gdot", flow.shear_rate());
  chk("e", flow.column_surface());
}



// Free-surface angle: material height per radial ring h(r) = (packed volume in the ring) /
// (ring's horizontal area), fitted by a straight line between the orifice edge and the wall
// (inner 15 % and outer 10 % of that span left out, rings with material only).
double BinDischargeScene::surface_angle(const CellField& q, const std::string& csv) const {
  const int nk = static_cast<int>(classes_.size());
  auto h = Kokkos::create_mirror_view_and_copy(HostMemSpace(), q);
  const int nb = 24;
  std::vector<CompensatedSum> acc(3 * nb);  // per ring: volume, material, volume x radius
  for (Index c = 0; c < mesh_->n_owned; ++c) {
    const double r = radius(c);
    const int b = std::min(nb - 1, static_cast<int>(r / geo_.R * nb));
    double phi = 0;
    for (int k = 0; k < nk; ++k) phi += h(c, k);
    const double v = mesh_->cell_volume_host(c);
    acc[b].add(v);
    acc[nb + b].add(v * phi / phi_flow_);
    acc[2 * nb + b].add(v * r);
  }
  std::vector<double> all(3 * nb);
  for (int i = 0; i < 3 * nb; ++i) all[i] = acc[i].value();
  all = Comm::world().sum_ordered(all);
  const std::vector<double> vol(all.begin(), all.begin() + nb), mat(all.begin() + nb, all.begin() + 2 * nb),
      rr(all.begin() + 2 * nb, all.end());
  const double r0 = geo_.r_o + 0.15 * (geo_.R - geo_.r_o), r1 = geo_.R - 0.1 * (geo_.R - geo_.r_o);
  if (!csv.empty() && Comm::world().root()) {
    // Final material height per ring next to the 32-degree cone from the orifice edge.
    write_file_atomic(csv, [&](std::ostream& os) {
      os << "r_m,height_m,repose_cone_height_m\n";
      const double tr = std::tan(deg_to_rad(repose_deg_));
      for (int b = 0; b < nb; ++b)
        if (vol[b] > 0) {
          const double r = rr[b] / vol[b];
          os << r << "," << mat[b] / vol[b] * geo_.H << "," << std::max(0.0, r - geo_.r_o) * tr << "\n";
        }
    });
  }
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (int b = 0; b < nb; ++b) {
    if (vol[b] <= 0) continue;
    const double r = rr[b] / vol[b];
    const double hh = mat[b] / vol[b] * geo_.H;
    if (r < r0 || r > r1 || hh <= 0) continue;
    sx += r;
    sy += hh;
    sxx += r * r;
    sxy += r * hh;
    ++n;
  }
  if (n < 2) return 0.0;
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return rad_to_deg(std::atan(slope));
}

}  // namespace granflow::bin_scene
