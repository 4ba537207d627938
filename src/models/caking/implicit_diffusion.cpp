// Implicit diffusion operator and its Jacobi-preconditioned conjugate-gradient solver.
#include "models/caking/implicit_diffusion.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>


#include "core/error.hpp"
#include "kernels/diffusion.hpp"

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

// p = z + beta p
template <class Exec>
void cg_direction(const Exec& exec, Index n, Real beta, const ConstScalarField& z, const ScalarField& p) {
  Kokkos::parallel_for(
      GF_LABEL("diffusion::cg_direction"), Kokkos::RangePolicy<Exec>(exec, 0, n),
      KOKKOS_LAMBDA(Index i) { p(i) = z(i) + beta * p(i); });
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
void ImplicitDiffusion::set_zero_flux(const Exec& exec, const Patch& p) {
  kernels::boundary_zero_flux(exec, p.face_begin, p.face_end, bc_coef_, bc_value_);
}

template <class Exec>
void ImplicitDiffusion::set_fixed_value(const Exec& exec, const Patch& p, Real value) {
  kernels::boundary_fixed_value(exec, p.face_begin, p.face_end, cond_, value, bc_coef_, bc_value_);
}

template <class Exec>
void ImplicitDiffusion::set_film(const Exec& exec, const Patch& p, Real h, Real value) {
  kernels::boundary_film(exec, p.face_begin, p.face_end, face_area_, cond_, h, value, bc_coef_, bc_value_);
}

template <class Exec>
SolveStats ImplicitDiffusion::solve(const Exec& exec, const ConstScalarField& capacity, const ConstScalarField& base_rhs,
                                    const ScalarField& u) {
  using Policy = Kokkos::RangePolicy<Exec>;
  const Index n = n_cells_;
  kernels::assemble_diffusion_rows(exec, n, n_interior_, row_map_, offsets_, cell_faces_, capacity, cond_, bc_coef_,
                                   values_);
  kernels::add_boundary_rhs(exec, n, n_interior_, offsets_, cell_faces_, bc_coef_, bc_value_, base_rhs, rhs_);
  jacobi_inverse(exec, n, row_map_, values_, inv_diag_);
  using RowMap = Kokkos::View<const Index*, Layout, MemSpace>;
  using Entries = RowMap;
  using Values = ConstScalarField;
  const RowMap rm = row_map_;
  const Entries en = entries_;
  const Values va = values_;

  SolveStats st;
  Real bsq = 0;
  {
    auto rhs = rhs_;
    Kokkos::parallel_reduce(
        GF_LABEL("diffusion::rhs_norm"), Policy(exec, 0, n), KOKKOS_LAMBDA(Index i, Real & a) { a += rhs(i) * rhs(i); },
        bsq);
  }
  const Real bnorm = std::sqrt(bsq);
  if (!std::isfinite(bnorm)) {
    // Name the first cell whose right-hand side is not finite (NaN/Inf in the state or sources).
    auto rhs = rhs_;
    Index bad = n;
    Kokkos::parallel_reduce(
        GF_LABEL("diffusion::find_nonfinite"), Policy(exec, 0, n),
        KOKKOS_LAMBDA(Index i, Index & first) {
          if (!math::isfinite(rhs(i)) && i < first) first = i;
        },
        Kokkos::Min<Index>(bad));
    std::ostringstream os;
    os << "implicit solve for " << name_ << ": right-hand side is not finite";
    if (bad < n)
      os << " in cell " << bad << " at (" << cell_x_(bad, 0) << ", " << cell_x_(bad, 1) << ", " << cell_x_(bad, 2)
         << ") m";
    os << " (NaN/Inf in the state or the sources)";
    throw NumericalError(os.str());
  }
  if (bnorm == 0.0) {
    Kokkos::deep_copy(exec, u, 0.0);
    exec.fence();
    return st;
  }
  // r = b - A u, z = D^-1 r, p = z; (r.r, r.z)
  kernels::CgSums s0;
  Kokkos::parallel_reduce(GF_LABEL("diffusion::cg_start"), Policy(exec, 0, n),
                          kernels::CgStart<RowMap, Entries, Values>{rm, en, va, rhs_, u, inv_diag_, r_, z_, p_}, s0);
  Real rnorm = std::sqrt(s0.a);
  // Converged when the residual has fallen by `tolerance` from that of the initial guess (the
  // previous state): the error is then relative to the change over the step, not to the field's
  // magnitude (T ~ 300 K), so a state at rest stays at rest to round-off. The floor is the
  // round-off level of the right-hand side itself.
  const Real r0 = rnorm;
  const Real target = std::max(settings_.tolerance * r0, 1e-15 * bnorm);
  Real rz = s0.b;
  int it = 0;
  while (rnorm > target && it < settings_.max_iterations) {
    Real pap = 0;
    Kokkos::parallel_reduce(GF_LABEL("diffusion::cg_matvec"), Policy(exec, 0, n),
                            kernels::CgMatvec<RowMap, Entries, Values>{rm, en, va, p_, ap_}, pap);
    if (!(pap > 0)) break;  // breakdown (matrix not SPD or p = 0): reported below
    const Real alpha = rz / pap;
    kernels::CgSums s;  // u += alpha p, r -= alpha A p, z = D^-1 r; (r.r, r.z)
    Kokkos::parallel_reduce(GF_LABEL("diffusion::cg_update"), Policy(exec, 0, n),
                            kernels::CgUpdate{alpha, p_, ap_, inv_diag_, u, r_, z_}, s);
    rnorm = std::sqrt(s.a);
    ++it;
    if (rnorm <= target) break;
    const Real rz_new = s.b;
    cg_direction(exec, n, rz_new / rz, z_, p_);  // p = z + beta p
    rz = rz_new;
  }
  exec.fence();  // u is complete for whatever runs next, on any execution space
  st.iterations = it;
  st.relative_residual = r0 > 0 ? rnorm / r0 : 0.0;
  if (!(rnorm <= target)) {
    std::ostringstream os;
    os << "implicit solve for " << name_ << " did not converge: relative residual " << st.relative_residual
       << " (of the initial residual) after " << it << " CG iterations (tolerance " << settings_.tolerance << ", limit "
       << settings_.max_iterations << ", " << n << " cells)";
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
  template void ImplicitDiffusion::set_zero_flux<E>(const E&, const Patch&);                                       \
  template void ImplicitDiffusion::set_fixed_value<E>(const E&, const Patch&, Real);                               \
  template void ImplicitDiffusion::set_film<E>(const E&, const Patch&, Real, Real);                                \
  template SolveStats ImplicitDiffusion::solve<E>(const E&, const ConstScalarField&, const ConstScalarField&,       \
                                                  const ScalarField&);                                              \
  template void ImplicitDiffusion::net_inflow<E>(const E&, const ConstScalarField&, const ScalarField&) const;     \
  template Real ImplicitDiffusion::boundary_inflow<E>(const E&, const ConstScalarField&) const;
GF_DIFFUSION_INSTANTIATE(ExecSpace)
#if GRANFLOW_HAS_SMALL_EXEC_SPACE
GF_DIFFUSION_INSTANTIATE(SmallExecSpace)
#endif
#undef GF_DIFFUSION_INSTANTIATE

}  // namespace granflow::caking
