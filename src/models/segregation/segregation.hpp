// SPDX-License-Identifier: BSD-3-Clause
// Size segregation in a sheared granular mixture (src/README.md; paper §2.1): percolation,
// shear-induced segregation (kinetic sieving) and diffusion, each switchable, for N classes, as
// the volume-neutral exchange hook of granflow::Transport (pairwise antisymmetric, so
// sum_i c_i u_seg,i = 0 exactly). Everything is proportional to the shear rate gdot supplied by
// the bulk-flow model and vanishes where gdot -> 0.
//
// Forms and coefficient defaults (all overridable in the case):
//  - percolation  u_i - u_j = -g_hat C_S min(d_i,d_j) ln(d_i/d_j) gdot,  C_S = 0.26
//    (Fan, Schlick, Umbanhowar, Ottino & Lueptow 2014, JFM 741; Schlick et al. 2015): coarse rise.
//  - shear-induced u_i - u_j = C_K ln(d_i/d_j) dbar^2 grad(gdot) chi(gdot), chi = gdot/(gdot+gdot_c):
//    coarse move up the shear-rate gradient, towards high shear. dbar^2 grad(gdot) is already a
//    velocity, so no reference shear rate is needed; chi only switches the term off smoothly in
//    stagnant material (gdot_c = 0.1 1/s). C_K = 1 [est]: the paper's coefficients came from DEM
//    (its refs [3], [12]) and are not published in the text.
//  - diffusion    D = C_D gdot dbar^2, C_D = 0.042 (Fan et al. 2015, PRE 92), dbar = sum c_i d_i.
// Steady uniform shear with percolation and diffusion only gives the logistic profile of the
// coarse concentration with length lambda = C_D dbar^2 / (C_S d_small ln(d_l/d_s)) (for fixed dbar).
#pragma once

#include <vector>

#include "core/mesh.hpp"
#include "io/case.hpp"
#include "kernels/drift.hpp"
#include "models/transport/transport.hpp"

namespace granflow {

struct SegregationOptions {
  bool percolation = true, shear = true, diffusion = true;
  Real C_S = 0.26, C_K = 1.0, C_D = 0.042, gdot_c = 0.1;
};

// Reads `segregation: {percolation: {enabled, C_S}, shear_induced: {enabled, C_K, gdot_c_1_s},
// diffusion: {enabled, C_D}}`; every key has the default above.
SegregationOptions read_segregation_options(const CaseNode& seg);

// E: the execution space of the drift kernels (ExecSpace in production: `Segregation`), M its
// memory space; instantiated for every space of the build (core/exec_spaces.hpp) for the
// per-backend tests (tests/physics/test_segregation.cpp).
template <class E>
class SegregationT {
 public:
  using M = MemOf<E>;
  // Diameters per class [m]; gravity along -z.
  SegregationT(const Mesh& mesh, const std::vector<Real>& diameters, SegregationOptions opt);

  // The shear rate the drifts use until the next call (cells, 1/s).
  void set_shear_rate(const ConstScalarFieldIn<M>& gdot) { gdot_ = gdot; }
  // Exchange hook for Transport::step (empty when every mechanism is off or only one class).
  typename TransportT<E>::ExchangeHook hook();
  bool active() const { return active_; }
  // Largest dt [s] keeping the exchange of every class within its content, for state q.
  Real stable_dt(const ConstCellFieldIn<M>& q, Real cfl);
  // Fills G for state q (interior faces) -- what the hook does, exposed for tests.
  void exchange(const ConstCellFieldIn<M>& q, const FaceFieldIn<M>& G, const ScalarFieldIn<M>& rate = ScalarFieldIn<M>()) const;
  const kernels::DriftParams& params() const { return p_; }

 private:
  const Mesh& mesh_;
  MeshViewsIn<M> mv_;
  kernels::DriftParams p_;
  bool active_ = false;
  ConstScalarFieldIn<M> gdot_;
  FaceFieldIn<M> G_;
  ScalarFieldIn<M> rate_;
};

#define GRANFLOW_SEGREGATION_EXTERN(S) extern template class SegregationT<S>;
GRANFLOW_FOR_EACH_EXEC_SPACE(GRANFLOW_SEGREGATION_EXTERN)
#undef GRANFLOW_SEGREGATION_EXTERN

using Segregation = SegregationT<ExecSpace>;

}  // namespace granflow
