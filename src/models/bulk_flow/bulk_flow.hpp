// SPDX-License-Identifier: BSD-3-Clause
// The bin scene's seam for a bulk-flow model (case key `bulk_flow.model`): what the scene asks of
// the flow each step, whatever the model (the kinematic level in kinematic.hpp today; a
// rheology-based level plugs in the same way). Default execution space, one object per run.
#pragma once

#include <cstddef>

#include "core/state.hpp"
#include "core/types.hpp"

namespace granflow {

// What a flow update and a step's fluxes report (monitors, summary).
struct FlowStats {
  int cg_iterations = 0;    // linear-solver iterations of the update (0 for a model without a solve)
  Real max_divergence = 0;  // |sum J| / sum |J| over full flowing cells below full cells (last step)
  Index flowing_cells = 0;  // state > 0 (last step)
  Index surface_cells = 0;  // state == 2 (last step)
  Index channel_columns = 0;
  int band_sweeps = 0;      // sweeps of the shear-band filter per step (fixed by the mesh)
};

// Per step the scene calls update(q) (the fractions' ghosts current), takes its CFL step from
// bulk_rate(), calls build_step_flux(dt, share) and advects the classes with transport_flux();
// the segregation reads shear_rate(); the field files show phi(), cell_velocity(), shear_rate(),
// column_surface(), state() and, where the model has one, pressure(); visit() carries the model's
// memory of the last step through a checkpoint.
class BulkFlowModel {
 public:
  virtual ~BulkFlowModel() = default;
  virtual FlowStats update(const ConstCellField& q) = 0;
  // The step's face fluxes for dt: a cell gives at most `share` of its content per step.
  virtual void build_step_flux(Real dt, Real share) = 0;
  virtual const FlowStats& stats() const = 0;
  virtual const ScalarField& transport_flux() const = 0;  // face flux [m^3/s] for the transport
  virtual const ScalarField& shear_rate() const = 0;      // |symmetric velocity gradient| [1/s]
  virtual const VecField& cell_velocity() const = 0;      // [m/s]
  virtual const ScalarField& phi() const = 0;             // solids volume fraction
  virtual const Kokkos::View<int*, Layout, MemSpace>& state() const = 0;  // 0 at rest, > 0 moving
  virtual const ScalarField& column_surface() const = 0;  // free-surface height over each cell [m]
  // The bulk's pressure [Pa] where the model solves for one (the mu(I) level), else nullptr.
  virtual const ScalarField* pressure() const { return nullptr; }
  virtual Real bulk_rate() const = 0;    // largest outflow per content [1/s]: dt <= cfl / rate
  // How many equal sub-steps the transport needs over the step dt with transport_flux() (after
  // build_step_flux): 1 where the model budgets its fluxes on the content (the kinematic level);
  // more where the step's fluxes can outgrow the CFL step taken from the previous ones.
  virtual int transport_substeps(Real /*dt*/) const { return 1; }
  virtual Real outlet_rate() const = 0;  // packed volume rate through the mesh's outlet [m^3/s]
  virtual Real shear_band_sigma_m() const = 0;  // width of the shear-rate filter (0: none)
  virtual std::size_t device_bytes() const = 0;
  virtual void visit(StateArchive& a) = 0;
};

}  // namespace granflow
