// SPDX-License-Identifier: BSD-3-Clause
// The accurate bulk-flow level of the bin (`bulk_flow.model: mu_i`): the granular material as
// the heavy phase of the incompressible two-phase solver (src/models/incompressible/) with the
// mu(I) viscosity, air as the light phase, so the outflow, the stagnant zones and the free
// surface follow from the rheology instead of being prescribed. The granular phase's volume
// fraction is the sum of the size classes, alpha = sum_k q_k / phi_max, set from the fractions
// before every step (TwoPhase::external_alpha); the classes are then carried by the bin's
// transport with the step's divergence-free volume fluxes (and the segregation drift on top), so
// segregation rides on the same velocity field, and alpha follows the classes. Boundaries by the
// bin meshes' patch names: the outlet and the top are openings at p = 0 (the orifice; the air
// above the fill), patches whose names begin with "wedge" slip (the axisymmetric wedge's sides),
// every other patch is a wall, no slip or with Coulomb friction. One rank; the generated bin
// meshes: the wedge (orthogonal cells) and the 3D O-grid (it runs, but is not validated: its core
// block's cells are not orthogonal); Gmsh meshes are refused until the non-orthogonal correction
// exists. Measured behaviour and what is not converged yet: cases/README.md.
#pragma once

#include <memory>
#include <string>

#include "core/mesh.hpp"
#include "models/bulk_flow/bulk_flow.hpp"
#include "models/incompressible/incompressible_flow.hpp"

namespace granflow {

struct MuIBinOptions {
  MuIRheology rheology;          // with its eta_max in Pa s (the pressure is in Pa)
  Real rho_bulk = 1000;          // the granular phase's density [kg/m^3] (bulk, at phi_max)
  Real rho_air = 1.204, mu_air = 1.813e-5;
  Real phi_max = 0.64;           // alpha = sum_k q_k / phi_max
  Real cfl = 0.5;                // the transport's: the flow's step is the transport's
  Real wall_friction = -1;       // mu_w of the walls (< 0: no slip)
  Real rest_speed = 1e-4;        // |u| below which a cell counts as at rest (state 0) [m/s]
  std::string outlet_patch = "orifice", top_patch = "top";
  caking::SolverSettings solver{1e-10, 5000};
  std::array<Real, 3> gravity{0, 0, -9.81};
};

class MuIBulkFlow final : public BulkFlowModel {
 public:
  MuIBulkFlow(const Mesh& mesh, MuIBinOptions opt);
  // alpha from the fractions; at the first call also the lithostatic initial pressure. Then the
  // step the flow's CFL allows (bulk_rate).
  FlowStats update(const ConstCellField& q) override;
  // One step of the flow over dt (share: the flow's CFL bounds what a cell gives).
  void build_step_flux(Real dt, Real share) override;
  const FlowStats& stats() const override { return stats_; }
  // The step's volume fluxes, air entering through the openings (outlet, top) left out: it
  // carries no solids, and the transport's outflow patches would let such a reversed flux bring
  // the owner's fractions in.
  const ScalarField& transport_flux() const override { return tflux_; }
  const ScalarField& shear_rate() const override { return gdot_; }
  const VecField& cell_velocity() const override { return u_; }
  const ScalarField& phi() const override { return phi_; }
  const Kokkos::View<int*, Layout, MemSpace>& state() const override { return state_; }
  // Not a column model: zero (the free surface is where alpha falls through 1/2).
  const ScalarField& column_surface() const override { return surface_; }
  const ScalarField* pressure() const override { return &flow_.pressure(); }
  Real bulk_rate() const override { return rate_; }
  // The step's fluxes come from the new velocity, whose outflow can exceed the CFL of the step
  // before (the step is chosen from it): sub-steps of the transport keep each within the cfl.
  int transport_substeps(Real dt) const override;
  Real outlet_rate() const override { return outlet_max_; }
  Real shear_band_sigma_m() const override { return 0; }
  std::size_t device_bytes() const override;
  void visit(StateArchive& a) override;

  const IncompressibleFlow& flow() const { return flow_; }
  const FlowStepStats& last_step() const { return last_; }
  long picard_unconverged_steps() const { return picard_unconverged_; }

 private:
  static std::vector<FlowPatch> patches(const Mesh& mesh, const MuIBinOptions& opt);
  static IncompressibleOptions flow_options(const MuIBinOptions& opt);
  void refresh_fields();

  const Mesh& mesh_;
  MuIBinOptions opt_;
  IncompressibleFlow flow_;
  FlowStats stats_;
  FlowStepStats last_;
  ScalarField gdot_, phi_, surface_, tflux_;
  VecField u_;
  Kokkos::View<int*, Layout, MemSpace> state_;
  Index outlet_ = -1, top_ = -1;  // the outlet and top patches' indices
  bool started_ = false;
  Real rate_ = 0, outlet_max_ = 0, flux_rate_ = 0;  // flux_rate_: the step's largest outflow per volume [1/s]
  long picard_unconverged_ = 0;
};

}  // namespace granflow
