// Implicit diffusion operator and its Jacobi-preconditioned conjugate-gradient solver.
#include "models/caking/implicit_diffusion.hpp"

#include <cmath>
#include <sstream>

#include <KokkosBlas1_axpby.hpp>
#include <KokkosBlas1_dot.hpp>
#include <KokkosBlas1_mult.hpp>
#include <KokkosBlas1_nrm2.hpp>
#include <KokkosSparse_spmv.hpp>

#include "core/error.hpp"
#include "kernels/diffusion.hpp"

namespace granflow::caking {

namespace {
ScalarField alloc(const std::string& label, Index n) {
  return ScalarField(Kokkos::view_alloc(label, Kokkos::WithoutInitializing), n);
}

template <class RowMap, class Values>
void jacobi_inverse(Index n, const RowMap& row_map, const Values& values, const ScalarField& inv_diag) {
  Kokkos::parallel_for(
      GF_LABEL("diffusion::jacobi"), CellPolicy(0, n),
      KOKKOS_LAMBDA(Index i) { inv_diag(i) = 1.0 / values(row_map(i)); });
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
  values_ = Matrix::values_type::non_const_type(p + "values", entries_.extent(0));
  rhs_ = alloc(p + "rhs", n_cells_);
  r_ = alloc(p + "r", n_cells_);
  z_ = alloc(p + "z", n_cells_);
  p_ = alloc(p + "p", n_cells_);
  ap_ = alloc(p + "ap", n_cells_);
  inv_diag_ = alloc(p + "inv_diag", n_cells_);
}

void ImplicitDiffusion::set_diffusivity(const ConstScalarField& gamma) {
  kernels::face_conductance(ExecSpace(), n_interior_, n_faces_, face_cells_, face_area_, d_own_, d_nb_, gamma, cond_);
}

void ImplicitDiffusion::set_zero_flux(const Patch& p) {
  kernels::boundary_zero_flux(ExecSpace(), p.face_begin, p.face_end, bc_coef_, bc_value_);
}

void ImplicitDiffusion::set_fixed_value(const Patch& p, Real value) {
  kernels::boundary_fixed_value(ExecSpace(), p.face_begin, p.face_end, cond_, value, bc_coef_, bc_value_);
}

void ImplicitDiffusion::set_film(const Patch& p, Real h, Real value) {
  kernels::boundary_film(ExecSpace(), p.face_begin, p.face_end, face_area_, cond_, h, value, bc_coef_, bc_value_);
}

SolveStats ImplicitDiffusion::solve(const ConstScalarField& capacity, const ConstScalarField& base_rhs,
                                    const ScalarField& u) {
  ExecSpace exec;
  kernels::assemble_diffusion_rows(exec, n_cells_, n_interior_, row_map_, offsets_, cell_faces_, capacity, cond_,
                                   bc_coef_, values_);
  kernels::add_boundary_rhs(exec, n_cells_, n_interior_, offsets_, cell_faces_, bc_coef_, bc_value_, base_rhs, rhs_);
  jacobi_inverse(n_cells_, row_map_, values_, inv_diag_);
  Matrix a("granflow::diffusion::matrix", n_cells_, n_cells_, static_cast<Index>(entries_.extent(0)), values_,
           row_map_, entries_);

  SolveStats st;
  const Real bnorm = KokkosBlas::nrm2(rhs_);
  if (!std::isfinite(bnorm)) {
    // Name the first cell whose right-hand side is not finite (NaN/Inf in the state or sources).
    auto rhs = rhs_;
    Index bad = n_cells_;
    Kokkos::parallel_reduce(
        GF_LABEL("diffusion::find_nonfinite"), CellPolicy(0, n_cells_),
        KOKKOS_LAMBDA(Index i, Index & first) {
          if (!math::isfinite(rhs(i)) && i < first) first = i;
        },
        Kokkos::Min<Index>(bad));
    std::ostringstream os;
    os << "implicit solve for " << name_ << ": right-hand side is not finite";
    if (bad < n_cells_)
      os << " in cell " << bad << " at (" << cell_x_(bad, 0) << ", " << cell_x_(bad, 1) << ", " << cell_x_(bad, 2)
         << ") m";
    os << " (NaN/Inf in the state or the sources)";
    throw NumericalError(os.str());
  }
  if (bnorm == 0.0) {
    Kokkos::deep_copy(u, 0.0);
    return st;
  }
  // r = b - A u
  Kokkos::deep_copy(r_, rhs_);
  KokkosSparse::spmv("N", -1.0, a, u, 1.0, r_);
  Real rnorm = KokkosBlas::nrm2(r_);
  // Converged when the residual has fallen by `tolerance` from that of the initial guess (the
  // previous state): the error is then relative to the change over the step, not to the field's
  // magnitude (T ~ 300 K), so a state at rest stays at rest to round-off. The floor is the
  // round-off level of the right-hand side itself.
  const Real r0 = rnorm;
  const Real target = std::max(settings_.tolerance * r0, 1e-15 * bnorm);
  KokkosBlas::mult(0.0, z_, 1.0, inv_diag_, r_);  // z = D^-1 r
  Kokkos::deep_copy(p_, z_);
  Real rz = KokkosBlas::dot(r_, z_);
  int it = 0;
  while (rnorm > target && it < settings_.max_iterations) {
    KokkosSparse::spmv("N", 1.0, a, p_, 0.0, ap_);
    const Real pap = KokkosBlas::dot(p_, ap_);
    if (!(pap > 0)) break;  // breakdown (matrix not SPD or p = 0): reported below
    const Real alpha = rz / pap;
    KokkosBlas::axpby(alpha, p_, 1.0, u);     // u += alpha p
    KokkosBlas::axpby(-alpha, ap_, 1.0, r_);  // r -= alpha A p
    rnorm = KokkosBlas::nrm2(r_);
    ++it;
    if (rnorm <= target) break;
    KokkosBlas::mult(0.0, z_, 1.0, inv_diag_, r_);
    const Real rz_new = KokkosBlas::dot(r_, z_);
    KokkosBlas::axpby(1.0, z_, rz_new / rz, p_);  // p = z + beta p
    rz = rz_new;
  }
  st.iterations = it;
  st.relative_residual = r0 > 0 ? rnorm / r0 : 0.0;
  if (!(rnorm <= target)) {
    std::ostringstream os;
    os << "implicit solve for " << name_ << " did not converge: relative residual " << st.relative_residual
       << " (of the initial residual) after " << it << " CG iterations (tolerance " << settings_.tolerance << ", limit "
       << settings_.max_iterations << ", " << n_cells_ << " cells)";
    throw NumericalError(os.str());
  }
  return st;
}

void ImplicitDiffusion::net_inflow(const ConstScalarField& u, const ScalarField& inflow) const {
  kernels::net_inflow(ExecSpace(), n_cells_, n_interior_, offsets_, cell_faces_, face_cells_, cond_, bc_coef_,
                      bc_value_, u, inflow);
}

Real ImplicitDiffusion::boundary_inflow(const Patch& p, const ConstScalarField& u) const {
  return kernels::boundary_inflow(ExecSpace(), p.face_begin, p.face_end, face_cells_, bc_coef_, bc_value_, u);
}

Real ImplicitDiffusion::boundary_inflow(const ConstScalarField& u) const {
  return kernels::boundary_inflow(ExecSpace(), n_interior_, n_faces_, face_cells_, bc_coef_, bc_value_, u);
}

}  // namespace granflow::caking
