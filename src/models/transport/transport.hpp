// SPDX-License-Identifier: BSD-3-Clause
// Explicit finite-volume transport of N size-class fractions by a bulk face flux U plus an
// optional volume-neutral exchange flux G (segregation drift), with SSP Runge–Kutta stages,
// bound-preserving flux limiting, per-patch boundary kernels, boundary-flux accounting for the
// conservation monitor, and the per-step numerical guard.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/exec_spaces.hpp"
#include "core/mesh.hpp"
#include "io/case.hpp"
#include "core/state.hpp"
#include "kernels/face_flux.hpp"
#include "kernels/gradient.hpp"

namespace granflow {

class Comm;
class Halo;
struct Decomposition;

struct TransportOptions {
  kernels::Limiter limiter = kernels::Limiter::VanLeer;  // Upwind means first order
  kernels::GradientScheme gradient = kernels::GradientScheme::LeastSquares;
  int rk_order = 2;       // 1 forward Euler, 2 SSP-RK2, 3 SSP-RK3
  Real cfl = 0.5;         // on the outgoing face fluxes of each cell
  Real phi_max = 0.64;    // random close packing of spheres (Scott & Kilgour 1969) [est for mixtures]
  int max_limiter_sweeps = 200;
  // What MUSCL reconstructs: each class's fraction (default), or only the composition, with the
  // solids flux left upwind (kernels::CompositionFaceFlux): what a bulk-flow model whose
  // budgets are made on the upwind phi needs (the bin). composition_share: the most of a class
  // a cell's advective outflow may take in one stage.
  bool composition = false;
  Real composition_share = 0.7;
  // A stage in one pass over the cells when the limiter finds nothing to limit
  // (kernels/fused_stage.hpp), bitwise the general path's result; false: always the general path
  // (the reference the tests compare the fused one with).
  bool fused = true;
};

struct PatchBC {
  BCKind kind = BCKind::Wall;
  std::vector<Real> inflow_fractions;  // per class, for Inflow
};

// Reads `transport:` (scheme, limiter, gradient, time_integration, cfl, phi_max) with defaults.
// default_reconstruction: "fractions" or "composition" (`reconstruction`, read with MUSCL only).
TransportOptions read_transport_options(const CaseNode& transport, Real default_phi_max = 0.64,
                                        const std::string& default_reconstruction = "fractions");
// Reads `boundaries:` (patch name -> {type, fractions}); unlisted patches are walls, wedge/front/
// back-like patches listed as symmetry. Unknown patch names are errors naming the mesh patches.
std::vector<PatchBC> read_boundaries(const CaseNode& boundaries, const Mesh& mesh, int n_classes, Real phi_max);

// E: the execution space the kernels run on (ExecSpace in production: `Transport`); its memory
// space M holds the work arrays and the fields passed in. Instantiated for every space of the
// build (core/exec_spaces.hpp) so the tests run on each (tests/physics/test_transport.cpp).
template <class E>
class TransportT {
 public:
  using exec_space = E;
  using M = MemOf<E>;
  // Fills G (faces x classes, zeroed before the call) with volume-neutral exchange fluxes [m^3/s]
  // for the stage state q; interior faces only.
  using ExchangeHook = std::function<void(const ConstCellFieldIn<M>& q, const FaceFieldIn<M>& G)>;

  TransportT(const Mesh& mesh, int n_classes, TransportOptions opt, std::vector<PatchBC> bcs, bool with_exchange);

  // Runs on a rank's local mesh: ghosts of the state, gradients and limiter factors are refreshed
  // through `halo` before they are read, dt and the limiter's global decisions are reduced over
  // the ranks, the guard reports the cell (global id) any rank found, and class volumes and
  // boundary outflows are summed over the ranks in rank order. Every owned cell's update is then
  // bitwise the one of the 1-rank run (see core/partition.hpp for the numbering that makes this
  // hold). An exchange hook must read only current ghosts (the stage state's are; any other cell
  // field it reads, such as a shear rate, is the caller's to refresh). The objects must outlive
  // the Transport.
  void set_parallel(const Comm* comm, const Halo* halo, const Decomposition* dec);

  // Largest dt with the configured CFL on the bulk flux U.
  Real stable_dt(const ConstScalarFieldIn<M>& U) const;
  // Advances q by dt. Throws NumericalError if the guard finds NaN, f < 0 or sum f > phi_max.
  // ghosts_current: the caller refreshed q's ghosts since q last changed (skips that exchange).
  void step(const CellFieldIn<M>& q, const ConstScalarFieldIn<M>& U, Real dt, const ExchangeHook& hook = nullptr,
            bool ghosts_current = false);
  // Throws NumericalError naming field, cell, class, position and time; otherwise returns the
  // smallest fraction and the largest packing (sum over classes) it found.
  struct Bounds {
    Real min_fraction = 0;
    Real max_packing = 0;
  };
  Bounds check(const ConstCellFieldIn<M>& q, Real time, const std::string& field) const;

  // Cumulative volume of each class that left the domain through each patch [m^3] (negative:
  // entered), indexed [patch][class], over all steps so far.
  const std::vector<std::vector<double>>& boundary_outflow() const { return outflow_; }
  std::vector<double> class_volumes(const ConstCellFieldIn<M>& q) const;  // sum_c q V per class
  const TransportOptions& options() const { return opt_; }
  std::size_t device_bytes() const;
  long steps() const { return steps_; }
  int last_limiter_sweeps() const { return last_sweeps_; }
  // Stages (over all steps) in which the bound-preserving limiter scaled some flux.
  long limited_stages() const { return limited_stages_; }
  // Stages (over all steps) done by the fused pass, and those it handed to the general path
  // because the limiter had to act (not counted in a checkpoint: a run's own statistics).
  long fused_stages() const { return fused_stages_; }
  long fused_fallbacks() const { return fused_fallbacks_; }
  // Checkpoint of what carries over between steps (the boundary outflow sums and the step count;
  // the work arrays are recomputed every stage). The fractions themselves are the caller's View.
  void visit(StateArchive& a);

 private:
  // q_spare: a work array the stage may use when q_out aliases q_base (the in-place last stage).
  void stage(const ConstCellFieldIn<M>& q_base, const ConstCellFieldIn<M>& q_in, Real a, Real b, Real weight, Real dt,
             const ConstScalarFieldIn<M>& U, const ExchangeHook& hook, const CellFieldIn<M>& q_out, const CellFieldIn<M>& q_spare);
  // The fused pass; false when the limiter would act (q_out then untouched when it aliases q_base).
  template <class Flux>
  bool fused(const Flux& flux, const ConstCellFieldIn<M>& q_base, const ConstCellFieldIn<M>& q_in, Real a, Real b, Real dt,
             const ConstScalarFieldIn<M>& U, const CellFieldIn<M>& q_out, const CellFieldIn<M>& q_spare);
  void add_boundary_outflow(Real weight, Real dt);

  bool parallel() const { return halo_ != nullptr; }

  const Mesh& mesh_;
  const Comm* comm_ = nullptr;
  const Halo* halo_ = nullptr;
  const Decomposition* dec_ = nullptr;
  MeshViewsIn<M> mv_;
  int ncls_;
  TransportOptions opt_;
  std::vector<PatchBC> bcs_;
  // All patches in one launch: the patch of each boundary face, each patch's kernels::BoundaryFlux,
  // the inflow fractions per patch, and the first outflow-sum slot of each patch (-1: walls).
  IndexViewIn<M> patch_of_;
  Kokkos::View<int*, Layout, M> patch_kind_;
  Kokkos::View<Real**, ClassLayout, M> patch_inflow_;
  Kokkos::View<int*, Layout, M> patch_slot_;
  int n_slots_ = 0;
  FaceFieldIn<M> F_, G_;
  GradFieldIn<M> grad_;
  kernels::LsqGeometryIn<M> lsq_;  // least-squares matrices of the cells (mesh-only, computed once)
  CellFieldIn<M> comp_;       // composition reconstruction: c = q / phi per cell
  ScalarFieldIn<M> theta_;    // and each cell's outflow share of the stage
  CellFieldIn<M> q1_, q2_, beta_;
  ScalarFieldIn<M> alpha_a_, alpha_b_;
  std::vector<std::vector<double>> outflow_;
  long steps_ = 0;
  int last_sweeps_ = 0;
  long limited_stages_ = 0;
  long fused_stages_ = 0, fused_fallbacks_ = 0;
  E exec_;
};

#define GRANFLOW_TRANSPORT_EXTERN(S) extern template class TransportT<S>;
GRANFLOW_FOR_EACH_EXEC_SPACE(GRANFLOW_TRANSPORT_EXTERN)
#undef GRANFLOW_TRANSPORT_EXTERN

// The production transport: the default execution space.
using Transport = TransportT<ExecSpace>;

}  // namespace granflow
