// SPDX-License-Identifier: BSD-3-Clause
// The kinematic bulk-flow model of a flat-bottomed bin in core flow (src/README.md,
// `bulk_flow: kinematic`): outflow rate from Beverloo or prescribed; the flowing channel is the
// set of cell columns above the orifice, each carrying a constant downward rate with the
// Nedderman–Tüzün profile at the orifice (so the field is discretely divergence-free in full
// material); material outside the channel is stagnant unless the free surface moves it: surface
// avalanches hold the free surface at the angle of repose and loose material settles. See
// kernels/kinematic_flow.hpp for the fluxes, the repose envelope on the tree of columns (material
// above the cone the downstream surface allows avalanches at once, mesh-independently) and the
// per-step budgets that keep 0 <= f_i and phi <= phi_flow < phi_max by construction. Works on
// layered bin meshes (wedge, 3D cylinder, extruded Gmsh bins) with the z axis vertical. A
// column need not be vertical, only a chain of cells across near-horizontal faces (|n_z| >= 0.5):
// in a conical hopper whose whole floor is the outlet (cases/meshes/conical_hopper.geo) the
// columns lean along the rays to the cone's apex and every column is a channel column, which
// is mass flow (all material moves, first in first out).
#pragma once

#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/constants.hpp"
#include "core/comm.hpp"
#include "core/error.hpp"
#include "core/exec_spaces.hpp"
#include "core/halo.hpp"
#include "core/mesh.hpp"
#include "core/partition.hpp"
#include "io/case.hpp"
#include "core/state.hpp"
#include "models/bulk_flow/bulk_flow.hpp"
#include "kernels/kinematic_flow.hpp"

namespace granflow {

struct KinematicOptions {
  // Nedderman–Tüzün kinematic constant B = B0 (2.5 mean diameters by default; Nedderman & Tüzün
  // 1979) [est]: sets the velocity profile across the orifice, w ~ exp(-r^2 / s0),
  // s0 = r_o^2 (plug flow with `channel_profile: plug`).
  Real B0_m = 0.01;
  Real B_slope = 0.0;
  bool nt_profile = true;
  Real repose_deg = 32.0;
  kernels::SurfaceParams surface;  // avalanche and settling speeds [est]
  std::string outlet_patch = "orifice";
  std::string top_patch = "top";
  // Width of the shear bands (standard deviation of the Gaussian filter of the cell shear rate,
  // kernels::shear_band_sweep) [m]. read_kinematic_options makes it `shear_band_d` = 2 mean
  // diameters [est]; 0 (the default here, for kernels and benchmarks that build the options
  // themselves): no filter, the raw cell shear rate, whose peak grows like 1/h.
  Real band_sigma_m = 0.0;
};

// Beverloo et al. (1961): W = C rho_b sqrt(g) (D0 - k d)^2.5 [kg/s]; returns the volume rate
// W / rho_b [m^3/s]. Throws std::domain_error when D0 <= k d (the caller names the case keys).
Real beverloo_volume_rate(Real C, Real k, Real orifice_diameter, Real particle_diameter, Real g = kStandardGravity);

// Mass-flow boundary of a conical hopper: the largest wall half-angle to the vertical [deg] at
// which a material of effective angle of internal friction delta and wall friction angle phi_w
// flows in mass flow, by the approximation to Jenike's (1964) boundary of Arnold & McLean (1976):
// theta_c = 90 - arccos((1 - sin delta) / (2 sin delta)) / 2 - phi_w (delta in [20, 70] deg).
// Negative: no conical hopper gives mass flow. Throws std::domain_error outside that delta range.
Real jenike_conical_mass_flow_limit_deg(Real delta_deg, Real phi_w_deg);

// Reads `bulk_flow:` keys other than the outflow rate (see cases/paper_bin.yaml for the list).
KinematicOptions read_kinematic_options(const CaseNode& bulk_flow, Real d_mean, Real repose_deg);

// The cell columns of a whole (undecomposed) bin mesh and what the model needs of them globally:
// every cell's column (the chain of cells upwards from a cell with none below, columns numbered
// by their bottom cell's id), the tree of columns for the repose envelope (parent, horizontal
// distance and slope, columns by tree level) and the Nedderman–Tüzün weight of every outlet face.
// Built once on the whole mesh (rank 0 under MPI) and broadcast; a rank's KinematicFlow keeps its
// own columns whole (see column_partition) and reads the tree for all columns.
struct ColumnTopology {
  std::vector<Index> bottom_cell;              // per column: the global id of its bottom cell (ascending)
  std::vector<Index> parent;                   // per column: parent column or -1 (a root)
  std::vector<Real> parent_distance, parent_slope;
  std::vector<Index> level_offsets, level_columns;
  std::vector<Index> outlet_faces;             // global ids of the outlet patch's faces (ascending)
  std::vector<Real> outlet_weight;             // per outlet face: A_f exp(-r^2 / r_o^2) (or A_f)
  Real weight_sum = 0;                         // sum of outlet_weight in face order
  std::vector<Index> column_of_cell;           // per cell of the whole mesh (not broadcast)
  std::vector<char> channel;                   // per column: holds channel cells (not broadcast)
  Index columns() const { return static_cast<Index>(bottom_cell.size()); }
  std::string pack() const;                    // without column_of_cell
  static ColumnTopology unpack(const std::string& bytes);
};
// InputError when the mesh is not layered, a cell has two outlet faces or channel columns overlap.
ColumnTopology build_column_topology(const Mesh& whole, const KinematicOptions& opt, Real sector);
// A partition of the whole mesh that keeps every column on one rank (partition_groups).
std::vector<int> column_partition(const Mesh& whole, const ColumnTopology& topo, int nparts, PartitionMethod method);

// A rank's share of a decomposed run (core/partition.hpp): every cell of an owned column is
// owned, ghosts are the side neighbours in other ranks' columns.
struct FlowParallel {
  const Comm* comm = nullptr;
  const Halo* halo = nullptr;
  const Decomposition* dec = nullptr;
};


// E: the execution space of the flow kernels (ExecSpace in production: `KinematicFlow`), M its
// memory space; instantiated for every space of the build (core/exec_spaces.hpp) for the
// per-backend tests (tests/physics/test_bulk_flow.cpp). A decomposed run needs M = MemSpace.
template <class E>
class KinematicFlowT {
 public:
  using M = MemOf<E>;
  // Q_full: volume rate of packed bulk for the full bin [m^3/s]; `sector` = mesh volume / full
  // bin volume (sin(a)/(2 pi) for a wedge of angle a, ~1 for a 3D mesh). A whole mesh on one rank.
  KinematicFlowT(const Mesh& mesh, KinematicOptions opt, Real phi_flow, Real Q_full, Real sector);
  // A rank's local mesh of a run decomposed by column_partition, with the whole mesh's topology.
  // Under MPI the ghost values every kernel reads are exchanged where they are made, the column
  // heights are shared by one allgather per update and the reductions are global, so every owned
  // value is bitwise the one of the 1-rank run. update() needs the fractions' ghosts current.
  KinematicFlowT(const Mesh& mesh, KinematicOptions opt, Real phi_flow, Real Q_full, Real sector,
                const ColumnTopology& topo, FlowParallel par);

  // From the fractions q: phi, the free surface per column, the desired surface rates (for the
  // CFL), and the velocity and shear rate of the last step's fluxes.
  FlowStats update(const ConstCellFieldIn<M>& q);
  // Builds the step's face fluxes for dt (after update()): every cell gives at most theta of its
  // content and none fills beyond phi_flow.
  void build_step_flux(Real dt, Real theta);
  const FlowStats& stats() const { return last_; }

  // Transport face flux [m^3/s] for granflow::Transport (solids rate / phi_donor).
  const ScalarFieldIn<M>& transport_flux() const { return UT_; }
  // Packed-bulk volume rates [m^3/s] of the last step: channel part and surface part.
  // (Made on demand from the step's solids rates: new Views, for checks and debugging.)
  ScalarFieldIn<M> kinematic_flux() const;
  ScalarFieldIn<M> surface_flux() const;
  const ScalarFieldIn<M>& shear_rate() const { return gdot_; }
  const VecFieldIn<M>& cell_velocity() const { return u_; }
  const ScalarFieldIn<M>& phi() const { return phi_; }
  // 0 stagnant/empty, 1 channel cell passing material on, 2 moved by a surface flux (last step).
  const Kokkos::View<int*, Layout, M>& state() const { return state_; }
  const Kokkos::View<int*, Layout, M>& channel_cells() const { return chan_cell_; }
  const ScalarFieldIn<M>& column_surface() const { return e_; }
  // Largest desired outflow per content [1/s] (bulk CFL: dt <= cfl / rate).
  Real bulk_rate() const { return rate_max_; }
  Real outlet_rate() const { return Q_mesh_; }  // packed m^3/s through the mesh's outlet
  const KinematicOptions& options() const { return opt_; }
  const kernels::FlowThresholds& thresholds() const { return th_; }
  std::size_t device_bytes() const;
  // What the next update() reads from the last step (velocity and shear rate of its fluxes,
  // pass-on rates, state, dt), all cell fields (so a decomposed run's checkpoint is the 1-rank
  // one), for a bitwise restart; everything else is recomputed from the fractions.
  void visit(StateArchive& a);

 private:
  void setup(const ColumnTopology& topo, Real phi_flow);
  bool parallel() const { return par_.comm && par_.comm->parallel(); }
  template <class V>
  void refresh(const V& v) const {
    if constexpr (std::is_same_v<M, MemSpace>) {
      if (parallel()) par_.halo->exchange(v);
    } else if (parallel()) {
      throw Error("KinematicFlow: a decomposed run needs the default memory space");
    }
  }

  const Mesh& mesh_;
  MeshViewsIn<M> mv_;
  FlowParallel par_;
  KinematicOptions opt_;
  kernels::FlowThresholds th_;
  Real Q_mesh_ = 0, rate_max_ = 0, dt_prev_ = 0;
  FlowStats last_;
  ScalarFieldIn<M> Js_, Jc_, vmax_, Ub_, UT_;
  ScalarFieldIn<M> phi_, gdot_, e_, z_bot_, z_top_, lambda_, mu_, jdown_, pass_, cell_rate_, col_rate_;
  IndexViewIn<M> up_, down_, ptr_, tmp_, col_off_, col_cells_, col_face_, all_off_, all_cells_;
  // Repose envelope on the tree of all columns (roots: the channel columns).
  IndexViewIn<M> col_of_cell_, col_parent_, lvl_cols_, lvl_off_, col_gid_;
  std::vector<Index> col_gid_host_, gather_order_;  // own columns' global ids; every rank's, in rank order
  ScalarFieldIn<M> col_dist_, col_tan_, env_, col_height_, own_height_;
  VecFieldIn<M> u_, u_next_;
  ScalarFieldIn<M> gdot_next_, gdot_tmp_, band_w_;
  Real band_alpha_ = 0;
  Kokkos::View<int*, Layout, M> state_, chan_cell_, chan_face_;
};

#define GRANFLOW_KINEMATIC_EXTERN(S) extern template class KinematicFlowT<S>;
GRANFLOW_FOR_EACH_EXEC_SPACE(GRANFLOW_KINEMATIC_EXTERN)
#undef GRANFLOW_KINEMATIC_EXTERN

using KinematicFlow = KinematicFlowT<ExecSpace>;

// The kinematic level as the bin scene's BulkFlowModel (`bulk_flow.model: kinematic`).
class KinematicBulkFlow final : public BulkFlowModel {
 public:
  template <class... A>
  explicit KinematicBulkFlow(A&&... args) : f_(std::forward<A>(args)...) {}
  FlowStats update(const ConstCellField& q) override { return f_.update(q); }
  void build_step_flux(Real dt, Real share) override { f_.build_step_flux(dt, share); }
  const FlowStats& stats() const override { return f_.stats(); }
  const ScalarField& transport_flux() const override { return f_.transport_flux(); }
  const ScalarField& shear_rate() const override { return f_.shear_rate(); }
  const VecField& cell_velocity() const override { return f_.cell_velocity(); }
  const ScalarField& phi() const override { return f_.phi(); }
  const Kokkos::View<int*, Layout, MemSpace>& state() const override { return f_.state(); }
  const ScalarField& column_surface() const override { return f_.column_surface(); }
  Real bulk_rate() const override { return f_.bulk_rate(); }
  Real outlet_rate() const override { return f_.outlet_rate(); }
  Real shear_band_sigma_m() const override { return f_.options().band_sigma_m; }
  std::size_t device_bytes() const override { return f_.device_bytes(); }
  void visit(StateArchive& a) override { f_.visit(a); }
  // The model itself, for what only the kinematic level has (its channel and surface fluxes).
  const KinematicFlow& kinematic() const { return f_; }
  KinematicFlow& kinematic() { return f_; }

 private:
  KinematicFlow f_;
};

}  // namespace granflow
