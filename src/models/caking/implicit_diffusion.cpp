// SPDX-License-Identifier: BSD-3-Clause
// Implicit diffusion operator and its Jacobi-preconditioned conjugate-gradient solver, built on
// Kokkos Kernels (KokkosSparse::CrsMatrix / spmv, KokkosBlas dot, nrm2, axpby, mult: models/linalg.hpp).
#include "models/caking/implicit_diffusion.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "kernels/diffusion.hpp"
#include "models/linalg.hpp"

namespace granflow::caking {

namespace {
ScalarField alloc(const std::string& label, Index n) {
  return ScalarField(Kokkos::view_alloc(label, Kokkos::WithoutInitializing), n);
}

template <class Exec, class RowMap, class Values>
void jacobi_inverse(const Exec& exec, Index n, const RowMap& row_map, const Values& values, const ScalarField& inv_diag) {
  Kokkos::parallel_for(
      GF_LABEL("diffusion::jacobi"), Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(Index i) { inv_diag(i) = 1.0 / values(row_map(i)); });
}

template <class Exec>
Index first_nonfinite(const Exec& exec, const ConstScalarField& v) {
  const Index n = static_cast<Index>(v.extent(0));
  Index bad = n;
  Kokkos::parallel_reduce(
      GF_LABEL("diffusion::find_nonfinite"), Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(Index i, Index & first) {
        if (!math::isfinite(v(i)) && i < first) first = i;
      },
      Kokkos::Min<Index>(bad));
  return bad;
}
}  // namespace

ImplicitDiffusion::ImplicitDiffusion(const Mesh& mesh, std::string field_name, SolverSettings settings)
    : name_(std::move(field_name)),
      settings_(settings),
      n_cells_(mesh.n_owned),
      n_interior_(mesh.n_interior_faces),
      n_faces_(mesh.n_faces),
      offsets_(mesh.cell_face_offsets),
      cell_faces_(mesh.cell_faces),
      face_cells_(mesh.face_cells),
      face_area_(mesh.face_area),
      cell_x_(mesh.cell_centroid_host) {
  const std::string p = "granflow::diffusion::" + name_ + "::";
  d_own_ = alloc(p + "d_own", n_faces_);
  d_nb_ = alloc(p + "d_nb", n_faces_);
  cond_ = ScalarField(p + "cond", n_faces_);
  bc_coef_ = ScalarField(p + "bc_coef", n_faces_);  // zero: closed until a BC is set
  bc_value_ = ScalarField(p + "bc_value", n_faces_);
  ExecSpace exec;
  kernels::face_normal_distances(exec, n_interior_, n_faces_, face_cells_, mesh.face_normal, mesh.face_centroid,
                                 mesh.cell_centroid, d_own_, d_nb_);
  kernels::diffusion_graph(exec, n_cells_, n_interior_, offsets_, cell_faces_, face_cells_, row_map_, entries_);
  values_ = ScalarField(p + "values", entries_.extent(0));
  rhs_ = alloc(p + "rhs", n_cells_);
  r_ = alloc(p + "r", n_cells_);
  z_ = alloc(p + "z", n_cells_);
  p_ = alloc(p + "p", n_cells_);
  ap_ = alloc(p + "ap", n_cells_);
  inv_diag_ = alloc(p + "inv_diag", n_cells_);
  exec.fence();  // later calls may run on another execution space instance
}

template <class Exec>
void ImplicitDiffusion::set_diffusivity(const Exec& exec, const ConstScalarField& gamma) {
  kernels::face_conductance(exec, n_interior_, n_faces_, face_cells_, face_area_, d_own_, d_nb_, gamma, cond_);
}

template <class Exec>
void ImplicitDiffusion::set_diffusivity_linear(const Exec& exec, const ConstScalarField& gamma) {
  kernels::face_conductance_linear(exec, n_interior_, n_faces_, face_cells_, face_area_, d_own_, d_nb_, gamma, cond_);
}

template <class Exec>
void ImplicitDiffusion::scale_interior_conductance(const Exec& exec, Real factor) {
  const auto cond = cond_;
  Kokkos::parallel_for(
      GF_LABEL("diffusion::scale_interior_conductance"), Kokkos::RangePolicy<Exec>(exec, 0, n_interior_),
      KOKKOS_LAMBDA(Index f) { cond(f) *= factor; });
}

template <class Exec>
void ImplicitDiffusion::set_zero_flux(const Exec& exec, const Patch& p) {
  kernels::boundary_zero_flux(exec, p.face_begin, p.face_end, bc_coef_, bc_value_);
}

template <class Exec>
void ImplicitDiffusion::set_fixed_value(const Exec& exec, const Patch& p, Real value) {
  kernels::boundary_fixed_value(exec, p.face_begin, p.face_end, cond_, value, bc_coef_, bc_value_);
}

template <class Exec>
void ImplicitDiffusion::set_fixed_value_scaled(const Exec& exec, const Patch& p, const ConstScalarField& scale,
                                               Real value) {
  kernels::boundary_fixed_value_scaled(exec, p.face_begin, p.face_end, n_interior_, cond_, scale, value, bc_coef_,
                                       bc_value_);
}

template <class Exec>
void ImplicitDiffusion::set_film(const Exec& exec, const Patch& p, Real h, Real value) {
  kernels::boundary_film(exec, p.face_begin, p.face_end, face_area_, cond_, h, value, bc_coef_, bc_value_);
}

template <class Exec>
std::string ImplicitDiffusion::where_nonfinite(const Exec& exec, const ConstScalarField& v) const {
  const Index bad = first_nonfinite(exec, v);
  if (bad >= n_cells_) return "";
  std::ostringstream os;
  os << " in cell " << bad << " at (" << cell_x_(bad, 0) << ", " << cell_x_(bad, 1) << ", " << cell_x_(bad, 2) << ") m";
  return os.str();
}

template <class Exec>
SolveStats ImplicitDiffusion::solve(const Exec& exec, const ConstScalarField& capacity, const ConstScalarField& base_rhs,
                                    const ScalarField& u, Real tolerance) {
  const Real tol = tolerance > 0 ? tolerance : settings_.tolerance;
  const Index n = n_cells_;
  kernels::assemble_diffusion_rows(exec, n, n_interior_, row_map_, offsets_, cell_faces_, capacity, cond_, bc_coef_,
                                   values_);
  kernels::add_boundary_rhs(exec, n, n_interior_, offsets_, cell_faces_, bc_coef_, bc_value_, base_rhs, rhs_);
  jacobi_inverse(exec, n, row_map_, values_, inv_diag_);
  // The matrix shares row_map_, entries_ and values_ (no copy): values_ was just assembled.
  const linalg::CrsMatrix<Exec> A("granflow::diffusion::" + name_, n, n, static_cast<Index>(entries_.extent(0)),
                                  values_, row_map_, entries_);

  SolveStats st;
  const Real bnorm = linalg::nrm2(exec, rhs_);
  if (!std::isfinite(bnorm)) {
    // Name the first cell whose right-hand side is not finite (NaN/Inf in the state or sources).
    std::ostringstream os;
    os << "implicit solve for " << name_ << ": right-hand side is not finite" << where_nonfinite(exec, rhs_)
       << " (NaN/Inf in the state or the sources)";
    throw NumericalError(os.str());
  }
  if (bnorm == 0.0) {
    Kokkos::deep_copy(exec, u, 0.0);
    exec.fence();
    return st;
  }
  // Jacobi-preconditioned CG (the preconditioner choice: cases/README.md, bag storage solver).
  // r = b - A u, z = D^-1 r, p = z
  Kokkos::deep_copy(exec, r_, rhs_);
  linalg::spmv(exec, -1.0, A, u, 1.0, r_);
  linalg::mult(exec, 0.0, z_, 1.0, inv_diag_, r_);
  Kokkos::deep_copy(exec, p_, z_);
  Real rnorm = linalg::nrm2(exec, r_);
  if (!std::isfinite(rnorm)) {
    // The right-hand side is finite: the initial guess or the matrix (capacity, conductances) is not.
    std::ostringstream os;
    const std::string guess = where_nonfinite(exec, u);
    os << "implicit solve for " << name_ << ": ";
    if (!guess.empty())
      os << "initial guess is not finite" << guess;
    else
      os << "initial residual is not finite" << where_nonfinite(exec, r_) << " (NaN/Inf in the capacity or the conductances)";
    throw NumericalError(os.str());
  }
  // Converged when the residual has fallen by `tolerance` from that of the initial guess (the
  // previous state): the error is then relative to the change over the step, not to the field's
  // magnitude (T ~ 300 K), so a state at rest stays at rest to round-off. The floor is the
  // round-off level of the right-hand side itself.
  const Real r0 = rnorm;
  const Real target = std::max(tol * r0, 1e-15 * bnorm);
  Real rz = linalg::dot(exec, r_, z_);
  int it = 0;
  while (rnorm > target && it < settings_.max_iterations) {
    linalg::spmv(exec, 1.0, A, p_, 0.0, ap_);  // ap = A p
    const Real pap = linalg::dot(exec, p_, ap_);
    if (!(pap > 0)) break;  // breakdown (matrix not SPD, p = 0 or not finite): reported below
    const Real alpha = rz / pap;
    linalg::axpby(exec, alpha, p_, 1.0, u);     // u += alpha p
    linalg::axpby(exec, -alpha, ap_, 1.0, r_);  // r -= alpha A p
    rnorm = linalg::nrm2(exec, r_);
    ++it;
    if (rnorm <= target) break;
    linalg::mult(exec, 0.0, z_, 1.0, inv_diag_, r_);  // z = D^-1 r
    const Real rz_new = linalg::dot(exec, r_, z_);
    linalg::axpby(exec, 1.0, z_, rz_new / rz, p_);  // p = z + beta p
    rz = rz_new;
  }
  exec.fence();  // u is complete for whatever runs next, on any execution space
  st.iterations = it;
  st.relative_residual = r0 > 0 ? rnorm / r0 : 0.0;
  if (!(rnorm <= target)) {
    std::ostringstream os;
    os << "implicit solve for " << name_ << " did not converge: relative residual " << st.relative_residual
       << " (of the initial residual) after " << it << " CG iterations (tolerance " << tol << ", limit "
       << settings_.max_iterations << ", " << n << " cells)";
    if (!std::isfinite(rnorm)) os << "; the residual is not finite" << where_nonfinite(exec, r_);
    throw NumericalError(os.str());
  }
  return st;
}

template <class Exec>
void ImplicitDiffusion::net_inflow(const Exec& exec, const ConstScalarField& u, const ScalarField& inflow) const {
  kernels::net_inflow(exec, n_cells_, n_interior_, offsets_, cell_faces_, face_cells_, cond_, bc_coef_, bc_value_, u,
                      inflow);
}

Real ImplicitDiffusion::boundary_inflow(const Patch& p, const ConstScalarField& u) const {
  return kernels::boundary_inflow(ExecSpace(), p.face_begin, p.face_end, face_cells_, bc_coef_, bc_value_, u);
}

template <class Exec>
Real ImplicitDiffusion::boundary_inflow(const Exec& exec, const ConstScalarField& u) const {
  return kernels::boundary_inflow(exec, n_interior_, n_faces_, face_cells_, bc_coef_, bc_value_, u);
}

// The execution spaces the operator runs on (SmallExecSpace is ExecSpace in most builds).
#define GF_DIFFUSION_INSTANTIATE(E)                                                                                 \
  template void ImplicitDiffusion::set_diffusivity<E>(const E&, const ConstScalarField&);                          \
  template void ImplicitDiffusion::set_diffusivity_linear<E>(const E&, const ConstScalarField&);                   \
  template void ImplicitDiffusion::scale_interior_conductance<E>(const E&, Real);                                  \
  template void ImplicitDiffusion::set_zero_flux<E>(const E&, const Patch&);                                       \
  template void ImplicitDiffusion::set_fixed_value<E>(const E&, const Patch&, Real);                               \
  template void ImplicitDiffusion::set_film<E>(const E&, const Patch&, Real, Real);                                \
  template void ImplicitDiffusion::set_fixed_value_scaled<E>(const E&, const Patch&, const ConstScalarField&, Real); \
  template SolveStats ImplicitDiffusion::solve<E>(const E&, const ConstScalarField&, const ConstScalarField&,       \
                                                  const ScalarField&, Real);                                        \
  template void ImplicitDiffusion::net_inflow<E>(const E&, const ConstScalarField&, const ScalarField&) const;     \
  template Real ImplicitDiffusion::boundary_inflow<E>(const E&, const ConstScalarField&) const;
GF_DIFFUSION_INSTANTIATE(ExecSpace)
#if GRANFLOW_HAS_SMALL_EXEC_SPACE
GF_DIFFUSION_INSTANTIATE(SmallExecSpace)
#endif
#undef GF_DIFFUSION_INSTANTIATE

}  // namespace granflow::caking
