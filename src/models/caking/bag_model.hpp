// SPDX-License-Identifier: BSD-3-Clause
// Coupled heat, vapour, sorption, condensation and bridge model for stored bulk solids
// (moisture-migration caking, Christakis et al. §2.3 / src/README.md), on any face-based FV mesh.
//
// Fields per cell: T, interstitial vapour density rho_v, adsorbed moisture X, bridge liquid W
// (kg/kg solids), solid-bridge mass S (kg/kg solids), neck radius b and Rumpf strength.
//   heat:        (rho c) dT/dt = div(k grad T) + L mdot
//   vapour:      eps d rho_v/dt = div(D_v(T) eps^p grad rho_v) - mdot
//   sorption:    rho_b dX/dt = mdot_a = rho_b k_m (X_eq(rho_v/rho_sat(T), T) - X)
//   condensation (bridge liquid, where a_w reaches the deliquescence activity a_c):
//                rho_b dW/dt = mdot_c = eps h_c (rho_v - a_c rho_sat(T)),  W >= 0
//   mdot = mdot_a + mdot_c; bridges: solute crystallises where the solids' moisture falls.
//
// Time integration (why): every step is backward Euler, so dt is limited by accuracy only. The
// sorption exchange is far stiffer than the diffusion (the vapour holds ~1 % of the water and
// relaxes to the solids in seconds to minutes), so it is not split off explicitly: the isotherm is
// linearised about the latest iterate, X^{n+1} is eliminated exactly from the implicit sorption
// law, and the result enters the vapour matrix as a positive diagonal term. The vapour system
// stays SPD and an M-matrix (no sign-changing or negative vapour), and the exchange is exact for
// the linearised isotherm at any k_m dt. The linearisation is limited so that the vapour
// right-hand side stays >= 0, and, in cells where the tangent solve took X below zero (flagged and
// re-solved in the active-set loop), so that X^{n+1} > 0 for every rho_v >= 0 (a flatter line
// through the same point): adsorbed moisture and vapour stay non-negative at any dt, and the Picard
// fixed point is still the nonlinear isotherm's. Condensation is a complementarity (W >= 0) handled by a
// small active-set loop: cells switch off -> condensing -> dried-out (evaporating exactly the
// liquid they hold), each switch followed by a re-solve. Temperature then takes the latent heat of
// the exchanged mass as a known source. `picard_passes` (default 2) repeats moisture -> heat with
// the new temperature, removing the lag of the splitting. Conservation by construction: after each
// solve the new state is formed from the exact discrete flux balance of the solved field:
// T = T^n + dt/(rho c V) (sum of face fluxes + L V mdot), and the exchange rate mdot of each cell
// is the vapour's own balance (face fluxes minus storage), the adsorbed moisture taking what the
// bridge liquid does not. Total water and energy therefore change only by round-off and by the
// boundary heat flow, whatever the solver residual; CG stops at a residual 1e-12 of the step's
// initial one, so a state at rest stays at rest. A step whose end state still violates a bound
// (or whose solves fail) is undone and redone in halves (BagSettings::max_step_halvings), counted.
#pragma once

#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "core/state.hpp"
#include "models/caking/ambient.hpp"
#include "models/caking/bridges.hpp"
#include "models/caking/implicit_diffusion.hpp"
#include "models/caking/isotherm.hpp"
#include "models/caking/psychrometrics.hpp"

namespace granflow::caking {

// Properties of one mesh region. A region with zero voidage holds no moisture (the wall).
struct RegionProps {
  std::string name;
  Real voidage = 0;                // eps
  Real solid_density = 0;          // kg/m^3 of the solid (bulk density = (1 - eps) rho_s)
  Real conductivity = 1;           // W/(m K), effective
  Real heat_capacity = 1;          // J/(m^3 K), effective volumetric (rho c)
  bool moist() const { return voidage > 0 && solid_density > 0; }
};

struct MoistureProps {
  GabIsotherm isotherm;
  Real sorption_rate = 1e-3;            // k_m, 1/s
  Real condensation_rate = 1.0;         // h_c, 1/s
  Real deliquescence_activity = 0.85;   // a_c, activity at which bridge liquid forms (<= 1)
  Real latent_heat = 2.45e6;            // J/kg released when vapour goes to the solids
  VapourDiffusivity vapour;             // D_v(T)
  Real tortuosity_exponent = 4.0 / 3.0; // D_eff = D_v eps^p (Millington-Quirk: p = 4/3)
  Real pressure = 101325;               // Pa, for the mixing ratio
};

enum class HeatBCKind { Adiabatic, Fixed, Film };

struct HeatBC {
  std::string patch;
  HeatBCKind kind = HeatBCKind::Adiabatic;
  Real film_coefficient = 10;  // W/(m^2 K)
  AmbientSchedule ambient;
};

struct BagSettings {
  std::vector<RegionProps> regions;  // indexed by the mesh's cell_region
  MoistureProps moisture;
  BridgeModel bridges;
  std::vector<HeatBC> heat_bcs;      // patches not listed are adiabatic; moisture is closed everywhere
  int picard_passes = 2;
  int active_set_iterations = 20;
  // A step that fails (a bound violated, the active set not settling, CG not converging) is undone
  // and retried as sub-steps of half the size, down to dt / 2^max_step_halvings; every halving is
  // counted (StepStats::halvings, the scene's summary). 0: fail at once.
  int max_step_halvings = 8;
  SolverSettings solver;
  // Meshes with fewer cells run their time steps on SmallExecSpace (core/types.hpp: Kokkos::Serial
  // in an OpenMP build, ExecSpace elsewhere). A step is ~10 kernels per CG iteration over the
  // whole mesh; below a few thousand cells each does less work than an OpenMP fork/join costs
  // (perf/bench_launch), so the thread pool only slows it down. 0: always ExecSpace.
  Index serial_below_cells = 4096;
};

struct BagDiagnostics {
  Real water_total = 0;        // kg: vapour + adsorbed + bridge liquid
  Real water_vapour = 0, water_adsorbed = 0, water_liquid = 0;
  Real energy = 0;             // J, relative to the initial temperature field's reference T0
  Real max_strength = 0;       // Pa
  Index max_strength_cell = 0;
  Real max_moisture = 0, min_moisture = 0;  // X + W, kg/kg, over moist cells
};

struct StepStats {
  int vapour_solves = 0, vapour_iterations = 0, heat_iterations = 0;
  int condensing_cells = 0;
  int halvings = 0;   // sub-step halvings this step needed (0: it went through at the full dt)
  int sub_steps = 1;  // sub-steps it took
};

class BagModel {
 public:
  BagModel(const Mesh& mesh, BagSettings settings);

  // Uniform equilibrium: temperature T0 and solids moisture x0 (kg/kg); the vapour is set to the
  // isotherm's activity (above the deliquescence point the excess becomes bridge liquid).
  void initialise_equilibrium(Real temp_k, Real x0);
  // Advances from t to t + dt. Throws NumericalError (field, cell, position, time) on NaN,
  // negative moisture or supersaturation without condensation that persists when the step is
  // retried in halves down to dt / 2^max_step_halvings (see BagSettings).
  StepStats step(Real t, Real dt);

  BagDiagnostics diagnostics() const;
  Real boundary_heat_in() const { return heat_in_; }        // J, integral of the boundary inflow
  Real boundary_heat_gross() const { return heat_gross_; }  // J, integral of |inflow|
  Real initial_water() const { return water0_; }
  Real initial_energy() const { return energy0_; }

  const ScalarField& temperature() const { return T_; }
  const ScalarField& vapour_density() const { return rv_; }
  const ScalarField& adsorbed() const { return X_; }
  const ScalarField& liquid() const { return W_; }
  const ScalarField& bridge_mass() const { return S_; }
  const ScalarField& neck_radius() const { return neck_; }
  const ScalarField& strength() const { return sigma_; }
  const ScalarField& exchange_rate() const { return mdot_; }  // kg/(m^3 s), vapour -> solids
  // Relative humidity of the interstitial air per cell (0 in dry regions), freshly computed.
  ScalarField relative_humidity_field() const;
  Real value_at(const ScalarField& f, Index cell) const;
  const BagSettings& settings() const { return settings_; }
  Index cells() const { return n_; }
  Index matrix_nnz() const { return heat_.nnz(); }
  // Checkpoint: the state fields, the condensation modes and the balance references and sums.
  // Everything else is recomputed within each step, so a restored model continues bitwise.
  void visit(StateArchive& a);

  // One backward-Euler step, no retry (step() wraps it with the halving fallback). Public only
  // because nvcc refuses extended device lambdas inside private member functions.
  StepStats advance(Real t, Real dt);
  template <class Exec>
  StepStats advance_on(const Exec& exec, Real t, Real dt);
  // Whether steps run on SmallExecSpace (BagSettings::serial_below_cells) rather than ExecSpace.
  bool runs_small() const { return small_; }

 private:
  void copy_backup(bool to_backup);
  template <class Exec>
  void set_heat_bcs(const Exec& exec, Real t_mid);
  template <class Exec>
  void check_state(const Exec& exec, Real t) const;

  const Mesh* mesh_;
  BagSettings settings_;
  Index n_ = 0;
  bool small_ = false;
  ImplicitDiffusion heat_, vap_;
  std::vector<const Patch*> bc_patch_;
  // Per-cell properties.
  ScalarField vol_, eps_, rhob_, rhoc_, kcell_, gamma_v_;
  // State and work.
  ScalarField T_, rv_, X_, W_, S_, neck_, sigma_, mdot_;
  ScalarField T_old_, rv_old_, X_old_, W_old_, T_m_, rv_star_, rv_sol_, T_sol_;
  ScalarField ga_, sa_, gc_, sc_, cap_, rhs_, inflow_;
  IndexView mode_;
  IndexView limit_;  // per cell and step: the lower positivity bound of the sorption line applies
  // The state at the start of a (sub-)step, restored when it must be retried in halves.
  ScalarField T_bk_, rv_bk_, X_bk_, W_bk_, S_bk_, neck_bk_, sigma_bk_, mdot_bk_;
  IndexView mode_bk_;
  Real heat_in_bk_ = 0, heat_gross_bk_ = 0;
  Real T0_ = 293.15;
  Real water0_ = 0, energy0_ = 0, heat_in_ = 0, heat_gross_ = 0;
};

}  // namespace granflow::caking
