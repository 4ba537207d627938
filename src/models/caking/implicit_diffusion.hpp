// SPDX-License-Identifier: BSD-3-Clause
// One implicit (backward-Euler) diffusion operator on a mesh: geometry and the CSR graph built
// once, face conductances and boundary coefficients refreshed per step, matrix values assembled
// in a kernel, and a Jacobi-preconditioned CG on Kokkos Kernels (KokkosSparse::CrsMatrix, spmv and
// KokkosBlas BLAS-1 through models/linalg.hpp) for the SPD system
//   (capacity_i + sum a_f + sum b_f) u_i - sum a_f u_nb = rhs_i + sum b_f u_ext.
#pragma once

#include <string>

#include "core/mesh.hpp"

namespace granflow::caking {

struct SolveStats {
  int iterations = 0;
  Real relative_residual = 0;
};

struct SolverSettings {
  Real tolerance = 1e-12;  // on ||r||_2 / ||r_0||_2, r_0 the residual of the initial guess
  int max_iterations = 5000;
};

class ImplicitDiffusion {
 public:
  ImplicitDiffusion() = default;
  ImplicitDiffusion(const Mesh& mesh, std::string field_name, SolverSettings settings = {});

  // Every operation runs on ExecSpace unless given an execution space instance: ExecSpace or
  // SmallExecSpace (core/types.hpp; the bag model runs small meshes there).
  // Face conductances from the per-cell diffusivity G (W/mK or m^2/s); zero G = impermeable.
  void set_diffusivity(const ConstScalarField& gamma) { set_diffusivity(ExecSpace(), gamma); }
  template <class Exec>
  void set_diffusivity(const Exec& exec, const ConstScalarField& gamma);
  // The same with G interpolated linearly to interior faces (kernels::face_conductance_linear).
  template <class Exec>
  void set_diffusivity_linear(const Exec& exec, const ConstScalarField& gamma);
  // Multiplies the interior faces' conductances by `factor` (the boundary faces' half-cell terms,
  // which the boundary conditions use, stay).
  template <class Exec>
  void scale_interior_conductance(const Exec& exec, Real factor);
  // Boundary conditions on one patch (call after set_diffusivity: they use the half-cell terms).
  void set_zero_flux(const Patch& p) { set_zero_flux(ExecSpace(), p); }
  void set_fixed_value(const Patch& p, Real value) { set_fixed_value(ExecSpace(), p, value); }
  void set_film(const Patch& p, Real h, Real value) { set_film(ExecSpace(), p, h, value); }
  template <class Exec>
  void set_zero_flux(const Exec& exec, const Patch& p);
  template <class Exec>
  void set_fixed_value(const Exec& exec, const Patch& p, Real value);
  template <class Exec>
  void set_film(const Exec& exec, const Patch& p, Real h, Real value);
  // A fixed value through the half-cell conductance times scale(f - first boundary face): a
  // partial condition (the normal part of a velocity component on a slip plane).
  template <class Exec>
  void set_fixed_value_scaled(const Exec& exec, const Patch& p, const ConstScalarField& scale, Real value);

  // Assembles with the given capacity (per cell, e.g. rho c V / dt) and solves for u, using u as
  // the initial guess. `base_rhs` excludes the boundary terms. Throws NumericalError naming the
  // field, the residual and the iteration count when CG does not converge, and the first cell
  // (index and centroid) when the right-hand side or the residual is not finite.
  SolveStats solve(const ConstScalarField& capacity, const ConstScalarField& base_rhs, const ScalarField& u) {
    return solve(ExecSpace(), capacity, base_rhs, u);
  }
  // tolerance > 0 replaces the settings' relative tolerance for this solve (an inner solve of a
  // nonlinear iteration, which needs no more accuracy than its next update).
  template <class Exec>
  SolveStats solve(const Exec& exec, const ConstScalarField& capacity, const ConstScalarField& base_rhs,
                   const ScalarField& u, Real tolerance = -1);

  // Net diffusive inflow into each cell for u (boundary terms included).
  void net_inflow(const ConstScalarField& u, const ScalarField& inflow) const { net_inflow(ExecSpace(), u, inflow); }
  template <class Exec>
  void net_inflow(const Exec& exec, const ConstScalarField& u, const ScalarField& inflow) const;
  // Inflow through one patch, or through all boundary faces.
  Real boundary_inflow(const Patch& p, const ConstScalarField& u) const;
  Real boundary_inflow(const ConstScalarField& u) const { return boundary_inflow(ExecSpace(), u); }
  template <class Exec>
  Real boundary_inflow(const Exec& exec, const ConstScalarField& u) const;

  Index rows() const { return n_cells_; }
  Index nnz() const { return static_cast<Index>(entries_.extent(0)); }
  const ScalarField& face_conductance() const { return cond_; }
  // 1 / (capacity_i + sum a_f + sum b_f) per row, as the last solve assembled it.
  const ScalarField& inverse_diagonal() const { return inv_diag_; }

 private:
  // " in cell i at (x, y, z) m" for the first non-finite entry of v, or "" when there is none.
  template <class Exec>
  std::string where_nonfinite(const Exec& exec, const ConstScalarField& v) const;

  std::string name_;
  SolverSettings settings_;
  Index n_cells_ = 0, n_interior_ = 0, n_faces_ = 0;
  ConstIndexView offsets_, cell_faces_;
  ConstFaceCellsView face_cells_;
  ConstScalarField face_area_;
  Kokkos::View<const Real* [3], Layout, HostMemSpace> cell_x_;  // for messages only
  ScalarField d_own_, d_nb_, cond_, bc_coef_, bc_value_;
  // CSR matrix (diagonal first in each row), wrapped by a KokkosSparse::CrsMatrix in solve().
  Kokkos::View<Index*, Layout, MemSpace> row_map_, entries_;
  ScalarField values_;
  ScalarField rhs_, r_, z_, p_, ap_, inv_diag_;
};

}  // namespace granflow::caking
