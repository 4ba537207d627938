// SPDX-License-Identifier: BSD-3-Clause
// bin_discharge: case reading (geometry, fill profile, outflow rate, models), the time loop
// (flow update -> dt -> transport with the segregation exchange -> guard -> monitors), and the
// summary figures (discharge time, stagnant volume and angle, channel breakthrough, outlet
// composition, mass balance).
#include "scenes/bin_discharge.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "core/comm.hpp"
#include "core/compensated_sum.hpp"
#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/halo.hpp"
#include "core/partition.hpp"
#include "io/field_writer.hpp"
#include "io/mesh_case.hpp"
#include "io/progress.hpp"
#include "models/bulk_flow/kinematic.hpp"
#include "models/segregation/segregation.hpp"
#include "models/size_classes.hpp"
#include "models/transport/transport.hpp"
#include "scenes/time_loop.hpp"

namespace granflow {

namespace {

// Per step, a cell gives up at most kBulkShare of each class through the bulk flux and at most
// kExchangeShare through the segregation exchange: 0.95 in all, so no class can reach zero (or
// go negative by round-off) in one step. The case's cfl must not exceed kBulkShare.
constexpr double kBulkShare = 0.7;
constexpr double kExchangeShare = 0.25;
// Sub-steps of the segregation exchange within one bulk step before the run stops as stiff.
constexpr long kMaxExchangeSubsteps = 10000;

// Composition of the fill: c(r, z) = wall(z) + (axis(z) - wall(z)) (1 - (r/R)^n), the axis and
// wall compositions varying linearly from the bottom (z = 0) to the fill level. n is fitted so
// the mass-weighted mean of the fitted class equals `mean` (when given).
struct FillSpec {
  double level = 0;
  std::vector<double> axis, wall, axis_top, wall_top, mean;
  double exponent = 2.0;
  int fit_class = -1;
};

struct Geometry {
  double R = 0.275, H = 0.77, r_o = 0.0375;
  double sector = 1.0;  // mesh volume / (pi R^2 H)
};

// Weighted packed fill sum_c w(c) phi(c) / phi_max (kernels stay out of member functions).
double weighted_fill(const ConstCellField& q, const ConstScalarField& w, Real phi_max, Index n) {
  const Index nk = static_cast<Index>(q.extent(1));
  CompensatedSum s;
  Kokkos::parallel_reduce(
      GF_LABEL("bin_weighted_fill"), CellPolicy(0, n),
      KOKKOS_LAMBDA(const Index c, CompensatedSum& a) {
        Real phi = 0;
        for (Index k = 0; k < nk; ++k) phi += q(c, k);
        a.add(w(c) * phi / phi_max);
      },
      NeumaierSum<>(s));
  return s.value();
}

class BinDischargeScene : public Scene {
 public:
  explicit BinDischargeScene(const CaseNode& root) {
    classes_ = read_size_classes(root, 1);
    const int nk = static_cast<int>(classes_.size());
    const CaseNode mat = root.section("material");
    rho_b_ = mat.number("bulk_density_kg_m3", 1000.0, Range::positive());
    repose_deg_ = mat.number("angle_of_repose_deg", 32.0, Range{0.0, 90.0, true, true});
    read_transport(root.section("transport"));
    const CaseNode mnode = root.child("mesh");
    const bool gmsh = read_geometry(mnode);
    const std::size_t bytes_per_cell = sizeof(Real) * (40 + 8 * nk) + 64;
    // Under MPI rank 0 builds the whole mesh and does everything that reads it (fill fit, outlet
    // and wall checks, column topology, partition); its errors reach every rank alike, its
    // results are broadcast, and each rank keeps only its local piece.
    const Comm& comm = Comm::world();
    mesh_ = build_on_root(comm, [&] { return build_mesh_from_case(mnode, bytes_per_cell); });
    if (!comm.root()) mnode.accept_all();  // read and checked on rank 0
    read_and_fit_fill(root.child("fill"), nk);
    const CaseNode bf = root.section("bulk_flow");
    read_outflow(bf, nk);
    kopt_ = read_kinematic_options(bf, d_mean_, repose_deg_);
    // Jenike's mass-flow boundary for a conical hopper, when the material's friction angles are given.
    Jenike jk;
    jk.given = mat.has("wall_friction_angle_deg") || mat.has("effective_friction_angle_deg");
    if (jk.given) {
      jk.phi_w = mat.number("wall_friction_angle_deg", Range{0.0, 60.0, true, true});
      jk.delta = mat.number("effective_friction_angle_deg", Range{20.0, 70.0, false, false});
      mass_flow_limit_deg_ = jenike_conical_mass_flow_limit_deg(jk.delta, jk.phi_w);
    }
    build_columns_and_partition(bf, mnode, gmsh, jk);
    sopt_ = read_segregation_options(root.section("segregation"));
    read_time_and_report(root);

    // Packed (settled or flowing) material sits 0.1 % below phi_max: full cells keep a little
    // room, so a local excess inflow in one step (several surface fluxes into one cell, solver
    // round-off) is absorbed where it happens instead of cascading through the incompressible
    // full material via the transport's packing limiter; the density correction of the
    // projection brings such cells back to phi_flow. The bulk density refers to phi_flow.
    phi_flow_ = topt_.phi_max * (1.0 - 1e-3);
  }

 private:
  // The case's transport section, with the bin's bound on the CFL number.
  void read_transport(const CaseNode& tnode) {
    // MUSCL in the bin reconstructs the composition only: the flow's budgets are made on the
    // upwind solids flux, which that keeps (bounds by construction, no limiter).
    topt_ = read_transport_options(tnode, 0.64, "composition");
    topt_.composition_share = kBulkShare;
    if (topt_.cfl > kBulkShare) {
      std::ostringstream os;
      os << "must be <= " << kBulkShare << " for bin_discharge (a draining cell may give up at most that share "
         << "of its content per step), got " << topt_.cfl;
      tnode.fail("cfl", os.str());
    }
  }

  // The mesh type (a bin mesh) and the bin's geometry: the generators' own keys (same defaults),
  // required for a Gmsh mesh. Returns whether the mesh is a Gmsh file.
  bool read_geometry(const CaseNode& mnode) {
    const std::string mtype = mnode.choice("type", {"line", "box", "wedge_bin", "cylinder_bin", "gmsh"});
    if (mtype != "wedge_bin" && mtype != "cylinder_bin" && mtype != "gmsh")
      mnode.fail("type", "bin_discharge needs a bin mesh: wedge_bin, cylinder_bin or gmsh (a flat-bottomed bin, "
                         "axis along z, orifice centred at x = y = 0)");
    if (mtype == "gmsh") {
      geo_.R = 0.5 * mnode.number("diameter_m", Range::positive());
      geo_.H = mnode.number("height_m", Range::positive());
      geo_.r_o = 0.5 * mnode.number("orifice_diameter_m", Range::positive());
      if (!(geo_.r_o < geo_.R))
        mnode.fail("orifice_diameter_m", "orifice diameter must be smaller than the bin diameter_m");
    } else {
      geo_.R = 0.5 * mnode.number("diameter_m", 0.55, Range::positive());
      geo_.H = mnode.number("height_m", 0.77, Range::positive());
      geo_.r_o = 0.5 * mnode.number("orifice_diameter_m", 0.075, Range::positive());
    }
    return mtype == "gmsh";
  }

  // The fill's radial composition, fitted on rank 0 to the mean and broadcast.
  void read_and_fit_fill(const CaseNode& fnode, int nk) {
    const Comm& comm = Comm::world();
    read_fill(fnode, nk);
    run_on_root(comm, [&] {
      geo_.sector = mesh_->total_volume() / (kPi * geo_.R * geo_.R * geo_.H);
      fit_fill(fnode);
    });
    {
      std::vector<double> v{geo_.sector, fill_.exponent};
      v.insert(v.end(), fill_mean_.begin(), fill_mean_.end());
      comm.bcast(v);
      geo_.sector = v[0];
      fill_.exponent = v[1];
      fill_mean_.assign(v.begin() + 2, v.end());
    }
  }

  // The outflow rate (packed bulk, full bin): prescribed, or Beverloo's correlation; and the
  // fill-mean diameter d_mean_ it and the flow model read.
  void read_outflow(const CaseNode& bf, int nk) {
    flow_model_ = bf.choice("model", "kinematic", {"kinematic"});
    const CaseNode of = bf.child("outflow");
    const std::string otype = of.choice("type", {"prescribed", "beverloo"});
    d_mean_ = 0;
    {
      const auto mc = mean_composition();
      for (int k = 0; k < nk; ++k) d_mean_ += mc[k] * classes_[k].diameter_m;
    }
    if (otype == "prescribed") {
      Q_full_ = of.number("volume_rate_m3_s", Range::positive());
    } else {
      // Beverloo et al. (1961); C = 0.58 (0.55-0.65), k = 1.5 (1.4-1.6) (Nedderman 1992; Mankoc et al. 2007).
      const double C = of.number("C", 0.58, Range::positive());
      const double kb = of.number("k", 1.5, Range::non_negative());
      const double d = of.number("particle_diameter_m", d_mean_, Range::positive());
      try {
        Q_full_ = beverloo_volume_rate(C, kb, 2 * geo_.r_o, d);
      } catch (const std::domain_error&) {
        std::ostringstream os;
        os << "Beverloo needs orifice diameter > k d: " << 2 * geo_.r_o << " m <= " << kb << " x " << d << " m";
        of.fail("k", os.str());
      }
    }
  }

  struct Jenike {
    bool given = false;
    double phi_w = 0, delta = 0;
  };

  // On rank 0: the outlet and wall checks and the column topology; then the partition into
  // whole columns (several ranks) and the topology every rank keeps.
  void build_columns_and_partition(const CaseNode& bf, const CaseNode& mnode, bool gmsh, const Jenike& jk) {
    const Comm& comm = Comm::world();
    ColumnTopology topo;
    run_on_root(comm, [&] {
      check_outlet_and_walls(bf, mnode, gmsh);
      // The kinematic model makes every column above the outlet flow, which a real hopper does
      // only with walls steeper than Jenike's limit.
      if (jk.given && !flat_floor_ && wall_half_angle_deg_ > mass_flow_limit_deg_)
        spdlog::warn("bin_discharge: the hopper wall is {:.1f} deg from the vertical, flatter than Jenike's mass-flow "
                     "limit of {:.1f} deg for wall friction {} deg and effective friction {} deg: a real hopper would "
                     "funnel-flow, while the kinematic model lets every column above the outlet flow",
                     wall_half_angle_deg_, mass_flow_limit_deg_, jk.phi_w, jk.delta);
      try {
        topo = build_column_topology(*mesh_, kopt_, geo_.sector);
      } catch (const InputError& e) {
        mnode.fail(gmsh ? "file" : "type", e.what());  // names the case file and the mesh
      }
    });
    {
      std::vector<double> v{geo_.sector, wall_half_angle_deg_, flat_floor_ ? 1.0 : 0.0};
      comm.bcast(v);
      geo_.sector = v[0];
      wall_half_angle_deg_ = v[1];
      flat_floor_ = v[2] != 0.0;
    }
    if (comm.parallel()) {
      std::string bytes = comm.root() ? topo.pack() : std::string();
      comm.bcast(bytes);
      if (!comm.root()) topo = ColumnTopology::unpack(bytes);
      // Every column stays whole on one rank (its height is a sum up the column).
      auto local = std::make_unique<Mesh>(distribute_mesh(
          mesh_.get(), comm, dec_,
          [&topo](const Mesh& g, int n, PartitionMethod pm) { return column_partition(g, topo, n, pm); }));
      global_mesh_ = std::move(mesh_);  // rank 0: for the output files; null elsewhere
      mesh_ = std::move(local);
      halo_ = Halo(*mesh_, dec_);
      if (const char* g = std::getenv("GRANFLOW_GPU_AWARE_MPI")) halo_.set_gpu_aware(std::string(g) == "1");
    } else {
      dec_ = serial_decomposition(*mesh_);
    }
    topo.column_of_cell = {};
    topo.channel = {};
    topo_ = std::move(topo);
  }

  // The time section (end, outputs, step bound, early stop, step budget) and the report section.
  void read_time_and_report(const CaseNode& root) {
    const CaseNode t = root.section("time");
    t_end_ = t.number("end_s", 120.0, Range::positive());
    out_dt_ = t.number("output_interval_s", 0.5, Range::positive());
    field_times_ = t.numbers("field_times_s", {2.0, 30.0, 60.0}, Range::non_negative(), 0);
    field_dt_ = t.number("field_interval_s", 0.0, Range::non_negative());
    dt_max_ = t.number("dt_max_s", 0.05, Range::positive());
    stop_window_ = t.number("stop_after_no_flow_s", 2.0, Range::non_negative());
    max_steps_ = t.integer("max_steps", 100000000, 1, 2000000000);
    check_cost(t);

    const CaseNode r = root.section("report");
    late_fraction_ = r.number("late_stage_mass_fraction", 0.2, Range{0.0, 1.0, true, false});
    early_fraction_ = r.number("early_stage_mass_fraction", 0.05, Range{0.0, 1.0, true, false});
    breakthrough_depth_ = r.number("breakthrough_depth_fraction", 0.05, Range{0.0, 1.0, true, true});
  }

 public:
  std::string name() const override { return "bin_discharge"; }
  bool supports_ranks() const override { return true; }
  std::size_t estimated_bytes() const override { return mesh_->device_bytes(); }
  double estimated_output_bytes() const override {
    // Field outputs: the class fractions and about 6 flow fields per cell; monitor rows: about 20
    // columns of 13 characters (lower bounds of outputs from check_cost).
    const double cells = static_cast<double>(dec_.n_global_cells);
    return min_field_outputs_ * cells * (static_cast<double>(classes_.size()) + 6) * sizeof(double) +
           min_monitor_rows_ * 20 * 13;
  }
  std::string figure_script() const override { return "plot_bin.py"; }

  Json run(const RunContext& ctx) override {
    const Comm& comm = Comm::world();
    Loop lp(*this, ctx, comm);
    const TimeLoopResult r = run_time_loop(ctx, {checkpoint_setup(ctx), "bin_discharge", t_end_, max_steps_, &comm}, lp);
    lp.finish(r.t, ctx);
    return summary(lp, r, ctx);
  }

 private:
  // The state of one run's time loop (run_time_loop drives it): the fractions, the segregation,
  // transport and flow models, the outputs, the outlet history and every counter of the summary.
  struct Loop final : TimeStepped {
    Loop(BinDischargeScene& scene, const RunContext& ctx, const Comm& comm_)
        : sc(scene),
          m(*scene.mesh_),
          comm(comm_),
          nk(static_cast<int>(scene.classes_.size())),
          outlet(static_cast<std::size_t>(m.find_patch(scene.kopt_.outlet_patch) - m.patches.data())),
          seg(m, diameters(scene.classes_), scene.sopt_),
          tr(m, nk, scene.topt_, outflow_bcs(m, outlet), seg.active()),
          flow_model(scene.make_flow(comm)),
          flow(*flow_model),
          q(GF_LABEL("fractions"), m.n_local, nk),
          w_axis(GF_LABEL("axis_weight"), m.n_local),
          no_flux(GF_LABEL("bin_no_flux"), m.n_faces),
          to_mass(scene.rho_b_ / scene.phi_flow_),
          hist_t{0.0},
          hist_out{std::vector<double>(nk, 0.0)},
          last_out(nk, 0.0) {
      if (comm.parallel()) tr.set_parallel(&comm, &sc.halo_, &sc.dec_);
      mean_achieved = sc.set_fill(q);
      spdlog::info("bin_discharge: fill profile exponent n = {:.4g}; achieved mean composition {}", sc.fill_.exponent,
                   format_vec(sc.fill_mean_));
      seen = tr.check(q, 0.0, "f");
      set_axis_weights();
      axis_start = axis_level();
      // Output (see FieldFiles): by default owned cells gathered to rank 0 in global order and
      // written there on the whole mesh, so the files are those of a 1-rank run whatever the rank
      // count; with --field-files per-rank every rank writes its own piece.
      fw = FieldWriter(ctx.out_dir, m, sc.global_mesh_.get(), ctx.resolved_case, comm, sc.dec_, ctx.field_files);
      if (ctx.field_files == FieldFiles::PerRank) sc.global_mesh_.reset();  // rank 0 needs only its piece
      std::vector<std::string> cols{"time_s", "discharged_mass_kg", "outlet_mass_rate_kg_s"};
      for (const auto& c : sc.classes_) cols.push_back("outlet_mass_fraction_" + c.name);
      for (const auto& c : sc.classes_) cols.push_back("discharged_mass_" + c.name + "_kg");
      cols.insert(cols.end(), {"bin_volume_m3", "axis_surface_m", "flowing_cells", "mass_balance_rel_error", "dt_s",
                               "cg_iterations", "max_divergence"});
      mon = MonitorTable(comm.root() ? join_path(ctx.out_dir, "monitors.csv") : std::string(), cols);
      v0 = tr.class_volumes(q);
      set_total();
      ftimes = sc.field_times_;
      std::sort(ftimes.begin(), ftimes.end());
      while (next_field < ftimes.size() && ftimes[next_field] <= 0) ++next_field;
      next_field_regular = sc.field_dt_ > 0 ? sc.field_dt_ : 1e300;
      next_out = sc.out_dt_;
    }
    static std::vector<Real> diameters(const std::vector<SizeClass>& classes) {
      std::vector<Real> d;
      for (const auto& c : classes) d.push_back(c.diameter_m);
      return d;
    }
    static std::vector<PatchBC> outflow_bcs(const Mesh& m, std::size_t outlet) {
      std::vector<PatchBC> bcs(m.patches.size());
      bcs[outlet].kind = BCKind::Outflow;
      return bcs;
    }
    // Axis cells for the channel breakthrough (r < r_o / 2, at least the innermost cells).
    void set_axis_weights() {
      auto h = Kokkos::create_mirror_view(w_axis);
      double rmin = 1e300;
      for (Index c = 0; c < m.n_owned; ++c) rmin = std::min(rmin, sc.radius(c));
      rmin = comm.min(rmin);
      const double rcut = std::max(0.5 * sc.geo_.r_o, rmin * 1.0001);
      CompensatedSum area;
      for (Index c = 0; c < m.n_local; ++c) {
        h(c) = sc.radius(c) <= rcut ? m.cell_volume_host(c) : 0.0;
        if (c < m.n_owned) area.add(h(c));
      }
      axis_area = comm.sum_ordered(area.value()) / sc.geo_.H;
      Kokkos::deep_copy(w_axis, h);
    }
    double axis_level() const {
      return comm.sum_ordered(weighted_fill(q, w_axis, sc.phi_flow_, m.n_owned)) / axis_area;
    }
    void set_total() {
      v0_total = 0;
      for (double x : v0) v0_total += x;
    }
    // The flow model reads the fractions at ghost cells; the transport's last stage wrote owned cells only.
    FlowStats flow_update() {
      if (comm.parallel()) sc.halo_.exchange(q);
      return flow.update(q);
    }
    const std::vector<double>& outlet_out() const { return tr.boundary_outflow()[outlet]; }
    std::pair<double, double> balance() {
      const auto v = tr.class_volumes(q);
      std::vector<double> out(nk, 0.0);
      for (const auto& p : tr.boundary_outflow())
        for (int k = 0; k < nk; ++k) out[k] += p[k];
      double err = 0;
      for (int k = 0; k < nk; ++k) err = std::max(err, std::fabs(v[k] - v0[k] + out[k]) / v0_total);
      worst_balance = std::max(worst_balance, err);
      double vol = 0;
      for (double x : v) vol += x;
      return std::make_pair(err, vol / sc.phi_flow_);
    }
    void record(double t, double dt_) {
      const auto& o = outlet_out();
      double tot = 0, dtot = 0;
      std::vector<double> frac(nk, 0.0);
      for (int k = 0; k < nk; ++k) {
        tot += o[k];
        dtot += o[k] - last_out[k];
      }
      for (int k = 0; k < nk; ++k) frac[k] = dtot > 0 ? (o[k] - last_out[k]) / dtot : 0.0;
      const double rate = t > last_mon_t ? dtot * to_mass / (t - last_mon_t) : 0.0;
      const auto [err, vol] = balance();
      std::vector<double> row{t, tot * to_mass, rate};
      row.insert(row.end(), frac.begin(), frac.end());
      for (int k = 0; k < nk; ++k) row.push_back(o[k] * to_mass);
      row.insert(row.end(), {vol / sc.geo_.sector, axis_level(), static_cast<double>(fs.flowing_cells), err, dt_,
                             static_cast<double>(fs.cg_iterations), fs.max_divergence});
      mon.add_row(row);
      last_out = o;
      last_mon_t = t;
    }
    void start() override {
      fs = flow_update();
      seg.set_shear_rate(flow.shear_rate());
      record(0.0, 0.0);
      sc.write_fields_impl(fw, q, flow, 0.0);
    }
    // The fractions, the flow model's memory of the last step, the transport's boundary sums and
    // every loop variable that later steps or outputs read.
    void visit(StateArchive& a) override {
      a.cells("fractions", q, &sc.dec_, &comm);
      StateArchive f = a.nested("flow."), t = a.nested("transport.");
      flow.visit(f);
      tr.visit(t);
      a("initial_class_volumes", v0);
      if (!a.saving()) {
        if (static_cast<int>(v0.size()) != nk)
          throw InputError(a.source() + ": checkpoint has another number of classes");
        set_total();
      }
      a("axis_level_start", axis_start);
      a("worst_balance", worst_balance);
      a("hist_t", hist_t);
      a.table("hist_out", hist_out, static_cast<std::size_t>(nk));
      a("last_out", last_out);
      a("last_mon_t", last_mon_t);
      a("breakthrough", breakthrough);
      a("next_out", next_out);
      a("next_field", next_field);
      a("next_field_regular", next_field_regular);
      a("dt", dt);
      a("max_cg", max_cg);
      a("max_div", max_div);
      a("limiter_steps", limiter_steps);
      a("split_steps", split_steps);
      a("exchange_substeps", exchange_substeps);
      a("no_flow_since", no_flow_since);
      a("min_fraction_seen", seen.min_fraction);
      a("max_packing_seen", seen.max_packing);
      visit_monitors(a, mon, comm.root());
      visit_field_history(a, fw, comm.root());
    }
    bool more(double t) const override { return t < sc.t_end_ * (1 - kTimeRelTol); }
    double advance(double t, long step) override {
      // Every step: the step's fluxes are budgeted on the current content (bounds by construction).
      fs = flow_update();
      max_cg = std::max(max_cg, fs.cg_iterations);
      max_div = std::max(max_div, fs.max_divergence);
      seg.set_shear_rate(flow.shear_rate());
      if (sc.debug_) sc.debug_check(kinematic_of(flow));
      const double rb = flow.bulk_rate();
      dt_bulk = rb > 0 ? sc.topt_.cfl / rb : 1e300;
      dt_seg = comm.min(seg.stable_dt(q, kExchangeShare));
      double stop = std::min(next_out, sc.t_end_);
      if (next_field < ftimes.size()) stop = std::min(stop, ftimes[next_field]);
      stop = std::min(stop, next_field_regular);
      // The step is the bulk flow's (its CFL, the output times); where the segregation exchange
      // is stiffer it is sub-cycled after the advection (Lie splitting). The exchange is volume-
      // neutral face by face, so phi, and with it every budget of the flow's fluxes, is untouched.
      dt = std::min({dt_bulk, sc.dt_max_, stop - t});
      if (!(dt > 0)) dt = std::max(stop - t, 1e-12);
      const bool split = seg.active() && dt_seg < dt;
      flow.build_step_flux(dt, kBulkShare);
      fs = flow.stats();
      bool limited = false;  // the packing limiter needed a second sweep in this step
      if (!split) {
        tr.step(q, flow.transport_flux(), dt, seg.hook(), /*ghosts_current=*/true);  // flow_update refreshed them
        limited = tr.last_limiter_sweeps() > 1;
      } else {
        tr.step(q, flow.transport_flux(), dt, nullptr, /*ghosts_current=*/true);
        limited = tr.last_limiter_sweeps() > 1;
        ++split_steps;
        limited = exchange_substeps_over(t) || limited;
      }
      if (sc.debug_) sc.debug_report(q, kinematic_of(flow));
      if (limited) ++limiter_steps;
      if (sc.debug_)
        spdlog::info("step {} t {:.4f} dt {:.3g} (bulk {:.3g}, seg {:.3g}) cg {} div {:.2e} flowing {} surface {} sweeps {}",
                     step, t, dt, dt_bulk, dt_seg, fs.cg_iterations, fs.max_divergence, fs.flowing_cells,
                     fs.surface_cells, tr.last_limiter_sweeps());
      return t + dt;
    }
    // Exchange sub-steps over the step dt from t, each within its own stable step for the state it
    // starts from (a cell the advection just filled may add a face). Returns whether the packing
    // limiter needed a second sweep in one of them.
    bool exchange_substeps_over(double t) {
      bool limited = false;
      double left = dt;
      for (long n = 0; left > 1e-12 * dt; ++n) {
        if (comm.parallel()) sc.halo_.exchange(q);
        const double ds = std::min(left, comm.min(seg.stable_dt(q, kExchangeShare)));
        if (n >= kMaxExchangeSubsteps) {
          std::ostringstream os;
          os << "bin_discharge: the segregation exchange needs more than " << kMaxExchangeSubsteps
             << " sub-steps in the bulk step of " << dt << " s at t = " << t << " s (its stable step is " << ds
             << " s: the shear rate or the segregation coefficients are extreme)";
          throw NumericalError(os.str());
        }
        tr.step(q, no_flux, ds, seg.hook(), /*ghosts_current=*/true);
        limited = limited || tr.last_limiter_sweeps() > 1;
        left -= ds;
        ++exchange_substeps;
      }
      return limited;
    }
    bool after_step(double t, long /*step*/, double dt_) override {
      const Transport::Bounds b = tr.check(q, t, "f");
      seen.min_fraction = std::min(seen.min_fraction, b.min_fraction);
      seen.max_packing = std::max(seen.max_packing, b.max_packing);
      hist_t.push_back(t);
      hist_out.push_back(outlet_out());
      if (breakthrough < 0) {
        const double a = axis_level();
        if (a < axis_start - sc.breakthrough_depth_ * sc.fill_.level) breakthrough = t;
      }
      if (t >= next_out * (1 - kTimeRelTol) || t >= sc.t_end_ * (1 - kTimeRelTol)) {
        record(t, dt_);
        next_out += sc.out_dt_;
      }
      bool wrote = false;
      if (next_field < ftimes.size() && t >= ftimes[next_field] * (1 - kTimeRelTol)) {
        sc.write_fields_impl(fw, q, flow, t);
        wrote = true;
        while (next_field < ftimes.size() && ftimes[next_field] <= t * (1 + kTimeRelTol)) ++next_field;
      }
      if (t >= next_field_regular * (1 - kTimeRelTol)) {
        if (!wrote) sc.write_fields_impl(fw, q, flow, t);
        next_field_regular += sc.field_dt_;
      }
      // Stop once the outlet has carried (almost) nothing for stop_window seconds.
      if (sc.stop_window_ > 0 && hist_t.size() > 2) {
        double win_out = 0;
        const auto& a = hist_out.back();
        const auto& b2 = hist_out[hist_out.size() - 2];
        for (int k = 0; k < nk; ++k) win_out += a[k] - b2[k];
        const double rate = win_out / dt_;
        if (rate < 1e-3 * flow.outlet_rate() * sc.phi_flow_) {
          if (no_flow_since < 0) no_flow_since = t;
          // Remaining field times are written from the final, static state (finish).
          if (t - no_flow_since >= sc.stop_window_) return false;
        } else {
          no_flow_since = -1;
        }
      }
      return true;
    }
    // After the loop: the last monitor row, the field times after the end of the flow (the state
    // no longer changes, so it is written there), the final balance and the debug dump.
    void finish(double t, const RunContext& ctx) {
      if (hist_t.back() > last_mon_t) record(t, dt);
      for (; next_field < ftimes.size(); ++next_field) {
        fs = flow_update();
        sc.write_fields_impl(fw, q, flow, ftimes[next_field]);
      }
      balance();
      if (sc.debug_ && !comm.parallel()) sc.debug_dump(q, kinematic_of(flow), ctx);
    }

    BinDischargeScene& sc;
    const Mesh& m;
    const Comm& comm;
    int nk;
    std::size_t outlet;  // the outlet patch
    Segregation seg;
    Transport tr;
    std::unique_ptr<BulkFlowModel> flow_model;  // bulk_flow.model
    BulkFlowModel& flow;
    CellField q;
    ScalarField w_axis;
    const ScalarField no_flux;
    double to_mass;  // kg per m^3 of solid
    std::vector<double> hist_t;
    std::vector<std::vector<double>> hist_out;
    std::vector<double> last_out;
    FieldWriter fw;
    MonitorTable mon;
    Transport::Bounds seen;
    FlowStats fs;
    std::vector<double> v0, ftimes;
    double mean_achieved = 0, axis_area = 0, axis_start = 0, v0_total = 0, worst_balance = 0, last_mon_t = 0;
    double breakthrough = -1, next_out = 0, next_field_regular = 0, dt = 0, dt_bulk = 1e300, dt_seg = 1e300;
    double max_div = 0, no_flow_since = -1;
    std::size_t next_field = 0;
    int max_cg = 0;
    long limiter_steps = 0;
    long split_steps = 0, exchange_substeps = 0;  // steps whose exchange was sub-cycled; its sub-steps
  };

  // The outlet's history reduced to the summary's figures: the time at which 99.5 % of the
  // finally discharged volume has left, and the composition of the whole, of the first
  // early_fraction and of the last late_fraction of the discharged mass.
  struct OutletFigures {
    double t_discharge = 0, vfinal = 0;
    std::vector<double> total, late, early;
  };
  OutletFigures outlet_figures(const Loop& lp) const {
    const int nk = lp.nk;
    const auto& hist_t = lp.hist_t;
    const auto& hist_out = lp.hist_out;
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
  void residue_summary(const Loop& lp, const RunContext& ctx, Json& s) const {
    const int nk = lp.nk;
    const auto vfin = lp.tr.class_volumes(lp.q);
    double stag = 0;
    for (double x : vfin) stag += x;
    Json retained;
    for (int k = 0; k < nk; ++k) retained[classes_[k].name] = stag > 0 ? vfin[k] / stag : 0.0;
    stag /= phi_flow_;
    const double angle = surface_angle(lp.q, join_path(ctx.out_dir, "final_surface_profile.csv"));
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
      s["geometric_discharge_time_s"] = (kPi * geo_.R * geo_.R * fill_.level - cone) / Q_full_;
    }
    // Any bin shape: the packed volume filled in at the start (full bin), the share of it left at
    // the end, and the time that volume takes at the outlet rate.
    const double filled = lp.v0_total / phi_flow_;
    s["filled_volume_m3"] = filled / geo_.sector;
    s["stagnant_fraction"] = filled > 0 ? stag / filled : 0.0;
    s["filled_volume_discharge_time_s"] = filled / geo_.sector / Q_full_;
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
      s["channel_breakthrough_time_s"] = lp.breakthrough;
      s["channel_breakthrough_definition"] = "first time the free surface on the axis is " +
                                              std::to_string(breakthrough_depth_) + " x fill level below its start";
    }
  }

  Json summary(const Loop& lp, const TimeLoopResult& r, const RunContext& ctx) const {
    const Mesh& m = *mesh_;
    const int nk = lp.nk;
    Json s;
    s["cells"] = dec_.n_global_cells;
    s["steps"] = r.steps;
    s["mass_balance_rel_error"] = lp.worst_balance;
    const OutletFigures o = outlet_figures(lp);
    s["discharge_time_s"] = o.t_discharge;
    s["discharge_time_definition"] = "time at which 99.5 % of the finally discharged mass has left";
    residue_summary(lp, ctx, s);
    Json total, late, early;
    for (int k = 0; k < nk; ++k) {
      total[classes_[k].name] = o.total[k];
      late[classes_[k].name] = o.late[k];
      early[classes_[k].name] = o.early[k];
    }
    s["outlet_mass_fraction_by_class"] = total;
    s["late_stage_outlet_mass_fraction_by_class"] = late;
    s["late_stage_definition"] = "last " + std::to_string(late_fraction_) + " of the discharged mass";
    s["early_stage_outlet_mass_fraction_by_class"] = early;
    Json fill;
    for (int k = 0; k < nk; ++k) fill[classes_[k].name] = fill_mean_[k];
    s["fill_mean_mass_fraction_by_class"] = fill;
    s["fill_profile_exponent"] = fill_.exponent;
    s["fill_mean_fit_class_fraction"] = lp.mean_achieved;
    s["discharged_mass_kg"] = o.vfinal * lp.to_mass;
    s["outlet_rate_full_bin_m3_s"] = Q_full_;
    s["sector_fraction"] = geo_.sector;
    s["max_projection_cg_iterations"] = lp.max_cg;
    s["max_flowing_divergence"] = lp.max_div;
    s["steps_with_limiter_sweeps"] = lp.limiter_steps;
    s["steps_with_limiter_sweeps_fraction"] =
        r.steps > 0 ? static_cast<double>(lp.limiter_steps) / static_cast<double>(r.steps) : 0.0;
    s["shear_band_sweeps"] = lp.flow.stats().band_sweeps;
    s["steps_with_exchange_substeps"] = lp.split_steps;
    s["exchange_substeps"] = lp.exchange_substeps;
    s["shear_band_sigma_m"] = lp.flow.shear_band_sigma_m();
    s["min_fraction_seen"] = lp.seen.min_fraction;
    s["max_packing_seen"] = lp.seen.max_packing;
    s["phi_max"] = topt_.phi_max;
    s["final_time_s"] = r.t;
    // Time loop only (no mesh build, partition or initial output; outputs inside the loop count).
    s["time_loop_wall_s"] = r.loop_wall_s;
    s["cell_steps_per_s"] = r.loop_wall_s > 0 ? static_cast<double>(dec_.n_global_cells) *
                                                    static_cast<double>(r.steps_this_run) / r.loop_wall_s
                                              : 0.0;
    s["memory_bytes_per_cell"] = lp.comm.max(static_cast<double>(m.device_bytes() + lp.tr.device_bytes() +
                                                                 lp.flow.device_bytes() + lp.q.span() * sizeof(Real)) /
                                             m.n_owned);  // the largest over the ranks
    return s;
  }

  // The bulk-flow model the case names (bulk_flow.model; read_outflow checks the name).
  std::unique_ptr<BulkFlowModel> make_flow(const Comm& comm) {
    if (flow_model_ != "kinematic") throw Error("bin_discharge: no bulk-flow model '" + flow_model_ + "'");
    return std::make_unique<KinematicBulkFlow>(*mesh_, kopt_, phi_flow_, Q_full_, geo_.sector, topo_,
                                               FlowParallel{&comm, &halo_, &dec_});
  }
  // The debug aids read the kinematic level's own fluxes.
  static KinematicFlow& kinematic_of(BulkFlowModel& f) {
    auto* k = dynamic_cast<KinematicBulkFlow*>(&f);
    if (!k) throw Error("bin_discharge: the debug output (GRANFLOW_BIN_DEBUG) needs bulk_flow.model: kinematic");
    return k->kinematic();
  }

  // Debug aid (GRANFLOW_BIN_DEBUG): the first cell whose new content is not finite or above the
  // packing limit, with the fluxes of its faces.
  void debug_report(const CellField& q, const KinematicFlow& flow) const {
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
  void debug_dump(const CellField& q, KinematicFlow& flow, const RunContext& ctx) const {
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

  static std::string format_vec(const std::vector<double>& v) { return format_list(v, 6); }

  void write_fields_impl(FieldWriter& fw, const CellField& q, const BulkFlowModel& flow, double t) const {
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

  void debug_check(const KinematicFlow& flow) const {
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

  // The run's cost before it starts. Its length is not known (dt follows the flow, and the run
  // stops once nothing has flowed for stop_after_no_flow_s), but it runs at least
  // t_min = min(end_s, stop_after_no_flow_s) (all of end_s when that rule is off), every step is at
  // most dt_max_s long and every monitor row and field output ends a step. Refuses when the
  // steps, monitor rows or field outputs in t_min alone exceed time.max_steps or the limits.
  void check_cost(const CaseNode& t) {
    const double t_min = stop_window_ > 0 ? std::min(t_end_, stop_window_) : t_end_;
    const double rows = std::floor(t_min / out_dt_ * (1 + 1e-12)) + 1;
    double fields = 1;  // t = 0
    for (double ft : field_times_) fields += ft > 0 && ft <= t_min ? 1 : 0;
    if (field_dt_ > 0) fields += std::floor(t_min / field_dt_ * (1 + 1e-12));
    const double steps = std::max({std::ceil(t_min / dt_max_ * (1 - 1e-12)), rows - 1, fields - 1});
    std::ostringstream os;
    os.precision(3);
    os << "within the first " << t_min << " s that every run lasts (min of end_s and stop_after_no_flow_s), ";
    if (fields > kMaxFieldOutputs) {
      os << "the case asks for " << fields << " field outputs, more than the limit of " << static_cast<long>(kMaxFieldOutputs);
      t.fail(field_dt_ > 0 ? "field_interval_s" : "field_times_s", os.str());
    }
    if (rows > kMaxMonitorRows) {
      os << "the case asks for " << rows << " monitor rows (output_interval_s " << out_dt_ << " s), more than the limit of "
         << kMaxMonitorRows;
      t.fail("output_interval_s", os.str());
    }
    if (!(steps <= static_cast<double>(max_steps_))) {
      os << "the run needs at least " << steps << " steps (dt_max_s " << dt_max_ << " s, outputs), more than time.max_steps = "
         << max_steps_;
      t.fail(steps == rows - 1 ? "output_interval_s" : (steps == fields - 1 ? "field_interval_s" : "dt_max_s"), os.str());
    }
    min_field_outputs_ = fields;
    min_monitor_rows_ = rows;
  }

  double radius(Index c) const {
    const double x = mesh_->cell_centroid_host(c, 0), y = mesh_->cell_centroid_host(c, 1);
    return std::sqrt(x * x + y * y);
  }

  void read_fill(const CaseNode& f, int nk) {
    fill_.level = f.number("level_m", geo_.H, Range{0.0, geo_.H, true, false});
    auto comp = [&](const std::string& key, const std::vector<double>* def) {
      std::vector<double> v = def ? f.numbers(key, *def, Range::unit(), nk, nk) : f.numbers(key, Range::unit(), nk, nk);
      double s = 0;
      for (double x : v) s += x;
      if (std::fabs(s - 1.0) > 1e-6) {
        std::ostringstream os;
        os << "mass fractions must sum to 1 (one per class), they sum to " << s;
        f.fail(key, os.str());
      }
      return v;
    };
    fill_.axis = comp("axis", nullptr);
    fill_.wall = comp("wall", nullptr);
    fill_.axis_top = comp("axis_top", &fill_.axis);
    fill_.wall_top = comp("wall_top", &fill_.wall);
    if (f.has("mean")) {
      fill_.mean = comp("mean", nullptr);
      // Fit on the class with the largest axis-wall contrast; the others must follow.
      double best = -1;
      for (int k = 0; k < nk; ++k) {
        const double d = std::fabs(fill_.axis[k] - fill_.wall[k]) + std::fabs(fill_.axis_top[k] - fill_.wall_top[k]);
        if (d > best) {
          best = d;
          fill_.fit_class = k;
        }
      }
      if (best <= 0) f.fail("mean", "axis and wall compositions are equal, so there is no profile to fit");
    } else {
      fill_.exponent = f.number("exponent", 2.0, Range::positive());
    }
  }

  // The profile exponent fitted to the requested mean (or the given exponent's mean) on the whole mesh.
  void fit_fill(const CaseNode& f) {
    if (!fill_.mean.empty())
      fit_exponent(f);
    else
      fill_mean_ = mean_composition_for(fill_.exponent);
  }

  // On the whole mesh: the outlet patch must face downwards (in the floor); a Gmsh mesh's share of
  // the full bin from its outlet area; the steepest converging wall.
  void check_outlet_and_walls(const CaseNode& bf, const CaseNode& mnode, bool gmsh) {
    const Patch* op = mesh_->find_patch(kopt_.outlet_patch);
    if (!op) bf.fail("outlet_patch", "the mesh has no patch '" + kopt_.outlet_patch + "'");
    // The orifice is in the floor: its faces must point down (gravity is along -z).
    auto fa = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh_->face_area);
    auto fn = Kokkos::create_mirror_view_and_copy(HostMemSpace(), mesh_->face_normal);
    double a = 0, an = 0;
    for (Index f = op->face_begin; f < op->face_end; ++f) {
      a += fa(f);
      an += fa(f) * fn(f, 2);
    }
    if (!(a > 0) || an / a > -0.5) {
      std::ostringstream os;
      os << "patch '" << kopt_.outlet_patch << "' does not face downwards (area-weighted outward normal z = "
         << (a > 0 ? an / a : 0.0) << ", must be < -0.5): the orifice must be in the bin's floor";
      bf.fail("outlet_patch", os.str());
    }
    // A Gmsh mesh may be any bin shape (a hopper's volume is not pi R^2 H), so the share of the
    // full bin it covers is its outlet area against the full orifice circle. The generators
    // keep the volume ratio (the same share for their exact polyhedra, and their results
    // stay bitwise as they were).
    if (gmsh) {
      geo_.sector = a / (kPi * geo_.r_o * geo_.r_o);
      if (!(geo_.sector <= 1.02)) {
        std::ostringstream os;
        os << "the mesh's outlet patch '" << kopt_.outlet_patch << "' has an area of " << a << " m^2, that of a circle "
           << 2 * std::sqrt(a / kPi) << " m across: it does not fit orifice_diameter_m = " << 2 * geo_.r_o << " m";
        mnode.fail("orifice_diameter_m", os.str());
      }
    }
    // Converging walls: the largest angle to the vertical of a downward-facing boundary face
    // outside the outlet (90 deg for a flat floor, the cone's half-angle for a conical hopper).
    double worst = 0;
    for (Index f = mesh_->n_interior_faces; f < mesh_->n_faces; ++f) {
      if (f >= op->face_begin && f < op->face_end) continue;
      if (fn(f, 2) < -1e-3) worst = std::max(worst, rad_to_deg(std::asin(std::min(1.0, -fn(f, 2)))));
    }
    wall_half_angle_deg_ = worst;
    flat_floor_ = worst > 89.0;
  }

  std::vector<double> composition(double r, double z, double n) const {
    std::vector<double> c(classes_.size());
    composition_from_g(1.0 - std::pow(std::min(1.0, r / geo_.R), n), z, c.data());
    return c;
  }

  // The profile at height z for the radial factor g = 1 - (r/R)^n, into c[0..classes).
  void composition_from_g(double g, double z, double* c) const {
    const int nk = static_cast<int>(classes_.size());
    const double a = std::clamp(z / fill_.level, 0.0, 1.0);
    for (int k = 0; k < nk; ++k) {
      const double ax = (1 - a) * fill_.axis[k] + a * fill_.axis_top[k];
      const double wl = (1 - a) * fill_.wall[k] + a * fill_.wall_top[k];
      c[k] = wl + (ax - wl) * g;
    }
  }

  // The cells below the fill level (in cell order) with their height, volume and the index of
  // their radius among the distinct radii: the cells of one column of a layered mesh share one,
  // so the exponent fit costs one pow per column instead of per cell (2M-cell meshes: 10^4 vs
  // 2 10^6 per evaluation). Same operations on the same numbers as composition(): bitwise equal.
  struct FillCells {
    std::vector<double> z, v, r_unique;
    std::vector<int> r_index;
  };
  const FillCells& fill_cells() const {
    if (fill_cells_built_) return fill_cells_;
    std::unordered_map<std::uint64_t, int> seen;
    for (Index c = 0; c < mesh_->n_owned; ++c) {
      const double zc = mesh_->cell_centroid_host(c, 2);
      if (zc > fill_.level) continue;
      const double r = radius(c);
      std::uint64_t bits;
      std::memcpy(&bits, &r, sizeof bits);
      const auto it = seen.emplace(bits, static_cast<int>(fill_cells_.r_unique.size()));
      if (it.second) fill_cells_.r_unique.push_back(r);
      fill_cells_.r_index.push_back(it.first->second);
      fill_cells_.z.push_back(zc);
      fill_cells_.v.push_back(mesh_->cell_volume_host(c));
    }
    fill_cells_built_ = true;
    return fill_cells_;
  }

  std::vector<double> mean_composition_for(double n) const {
    const int nk = static_cast<int>(classes_.size());
    const FillCells& fc = fill_cells();
    std::vector<double> g(fc.r_unique.size());
    for (std::size_t i = 0; i < g.size(); ++i) g[i] = 1.0 - std::pow(std::min(1.0, fc.r_unique[i] / geo_.R), n);
    std::vector<double> s(nk, 0.0), cc(nk);
    double w = 0;
    for (std::size_t i = 0; i < fc.z.size(); ++i) {
      composition_from_g(g[fc.r_index[i]], fc.z[i], cc.data());
      const double v = fc.v[i];
      for (int k = 0; k < nk; ++k) s[k] += v * cc[k];
      w += v;
    }
    for (auto& x : s) x /= std::max(w, 1e-300);
    return s;
  }

  std::vector<double> mean_composition() const { return fill_mean_; }

  void fit_exponent(const CaseNode& f) {
    const int k = fill_.fit_class;
    const double target = fill_.mean[k];
    double lo = std::log(1e-3), hi = std::log(1e4);
    auto val = [&](double ln) { return mean_composition_for(std::exp(ln))[k]; };
    const double vlo = val(lo), vhi = val(hi);
    if ((target - vlo) * (target - vhi) > 0) {
      std::ostringstream os;
      os << "mean fraction " << target << " of class " << classes_[k].name
         << " cannot be reached by the radial profile between wall and axis compositions (reachable: " << vlo << " to "
         << vhi << ")";
      f.fail("mean", os.str());
    }
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      // Converged to adjacent doubles: every further pass would leave exp(0.5 (lo + hi)) = exp(mid)
      // (it moves lo or hi onto mid at most), so stopping here gives the same exponent bit for bit.
      if (mid == lo || mid == hi) break;
      if ((val(mid) - target) * (vlo - target) > 0)
        lo = mid;
      else
        hi = mid;
    }
    fill_.exponent = std::exp(0.5 * (lo + hi));
    fill_mean_ = mean_composition_for(fill_.exponent);
    for (std::size_t j = 0; j < fill_mean_.size(); ++j)
      if (std::fabs(fill_mean_[j] - fill_.mean[j]) > 1e-3) {
        std::ostringstream os;
        os << "fitting class " << classes_[k].name << " gives a mean of " << fill_mean_[j] << " for class "
           << classes_[j].name << ", not the requested " << fill_.mean[j]
           << "; the mean must lie between the axis and wall compositions in the same proportion for every class";
        f.fail("mean", os.str());
      }
  }

  // Fills cells below the fill level with packed material of the profile's composition; returns
  // the achieved mean of the fitted class (mass-weighted over the filled material).
  double set_fill(const CellField& q) {
    const int nk = static_cast<int>(classes_.size());
    auto h = Kokkos::create_mirror_view(q);
    std::vector<CompensatedSum> acc(nk + 1);  // per class, then the volume
    for (Index c = 0; c < mesh_->n_local; ++c) {
      const double zc = mesh_->cell_centroid_host(c, 2);
      for (int k = 0; k < nk; ++k) h(c, k) = 0.0;
      if (zc > fill_.level) continue;
      const auto cc = composition(radius(c), zc, fill_.exponent);
      for (int k = 0; k < nk; ++k) {
        h(c, k) = phi_flow_ * cc[k];
        if (c < mesh_->n_owned) acc[k].add(mesh_->cell_volume_host(c) * cc[k]);
      }
      if (c < mesh_->n_owned) acc[nk].add(mesh_->cell_volume_host(c));
    }
    Kokkos::deep_copy(q, h);
    std::vector<double> s(nk + 1);
    for (int k = 0; k <= nk; ++k) s[k] = acc[k].value();
    s = Comm::world().sum_ordered(s);
    const double w = s.back();
    s.pop_back();
    for (auto& x : s) x /= w;
    fill_mean_ = s;
    return fill_.fit_class >= 0 ? s[fill_.fit_class] : s[0];
  }

  // Free-surface angle: material height per radial ring h(r) = (packed volume in the ring) /
  // (ring's horizontal area), fitted by a straight line between the orifice edge and the wall
  // (inner 15 % and outer 10 % of that span left out, rings with material only).
  double surface_angle(const CellField& q, const std::string& csv = "") const {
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

  std::string flow_model_ = "kinematic";  // bulk_flow.model
  std::vector<SizeClass> classes_;
  double rho_b_ = 1000, repose_deg_ = 32, d_mean_ = 0, Q_full_ = 0, phi_flow_ = 0.64;
  TransportOptions topt_;
  Geometry geo_;
  std::unique_ptr<Mesh> mesh_;         // this rank's mesh (the whole one on one rank)
  std::unique_ptr<Mesh> global_mesh_;  // rank 0 of a multi-rank run: for the output files
  Decomposition dec_;
  Halo halo_;
  ColumnTopology topo_;
  FillSpec fill_;
  std::vector<double> fill_mean_;
  KinematicOptions kopt_;
  SegregationOptions sopt_;
  double t_end_ = 120, out_dt_ = 0.5, field_dt_ = 0, dt_max_ = 0.05, stop_window_ = 2;
  double min_field_outputs_ = 0, min_monitor_rows_ = 0;  // lower bounds (check_cost)
  std::vector<double> field_times_;
  long max_steps_ = 0;
  bool debug_ = std::getenv("GRANFLOW_BIN_DEBUG") != nullptr;
  double late_fraction_ = 0.2, early_fraction_ = 0.05, breakthrough_depth_ = 0.05;
  double wall_half_angle_deg_ = 90, mass_flow_limit_deg_ = -2;
  bool flat_floor_ = true;
  mutable FillCells fill_cells_;
  mutable bool fill_cells_built_ = false;
};

}  // namespace

std::unique_ptr<Scene> make_bin_discharge_scene(const CaseNode& root) {
  return std::make_unique<BinDischargeScene>(root);
}

}  // namespace granflow
