// Kinematic bulk flow: case options, Beverloo rate, and the per-update pipeline
// classify -> masked NT flux -> projection (Jacobi CG) -> surface fluxes -> transport flux -> shear.
#include "models/bulk_flow/kinematic.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <KokkosBlas1_axpby.hpp>
#include <KokkosBlas1_dot.hpp>
#include <KokkosBlas1_mult.hpp>
#include <KokkosBlas1_nrm2.hpp>
#include <KokkosBlas1_update.hpp>
#include <KokkosSparse_spmv.hpp>

#include "core/error.hpp"
#include "kernels/diffusion.hpp"
#include "kernels/drift.hpp"

namespace granflow {

Real beverloo_volume_rate(Real C, Real k, Real D0, Real d, Real g) {
  const Real e = D0 - k * d;
  if (!(e > 0)) throw std::domain_error("Beverloo: orifice diameter must exceed k d");
  return C * std::sqrt(g) * std::pow(e, 2.5);
}

KinematicOptions read_kinematic_options(const CaseNode& b, Real d_mean, Real repose_deg) {
  KinematicOptions o;
  o.repose_deg = repose_deg;
  // B = 2.5 mean particle diameters by default (Nedderman 1992: B ~ 2-3 d) [est].
  o.B0_m = b.number("B_m", 2.5 * d_mean, Range::positive());
  o.B_slope = b.number("B_height_slope", 0.0, Range::between(0.0, 1.0));
  o.flow_threshold = b.number("flow_threshold", 0.01, Range::open_unit());
  o.surface.avalanche_speed = b.number("avalanche_speed_m_s", 0.5, Range::positive());
  o.surface.relax_tan = b.number("avalanche_relax_tan", 0.05, Range{0.0, 10.0, true, false});
  o.surface.settle_speed = b.number("settling_speed_m_s", 1.0, Range::positive());
  o.surface.tan_repose = std::tan(repose_deg * M_PI / 180.0);
  o.outlet_patch = b.string("outlet_patch", "orifice");
  o.top_patch = b.string("top_patch", "top");
  o.cg_tolerance = b.number("projection_tolerance", 1e-8, Range{0.0, 1e-3, true, false});
  o.cg_max_iterations = static_cast<int>(b.integer("projection_max_iterations", 5000, 10, 1000000));
  return o;
}

namespace {
ScalarField alloc(const char* label, Index n) {
  return ScalarField(Kokkos::view_alloc(std::string("granflow::kinematic::") + label, Kokkos::WithoutInitializing), n);
}
}  // namespace

KinematicFlow::KinematicFlow(const Mesh& mesh, KinematicOptions opt, Real phi_flow, Real Q_full, Real sector)
    : mesh_(mesh), mv_(mesh.views()), opt_(std::move(opt)) {
  th_.phi_flow = phi_flow;
  th_.phi_full = phi_flow * (1.0 - 1e-3);
  th_.phi_min = 1e-9 * phi_flow;
  const Index nc = mesh.n_local, nf = mesh.n_faces;
  const Patch* out = mesh.find_patch(opt_.outlet_patch);
  const Patch* top = mesh.find_patch(opt_.top_patch);
  if (!out || out->size() == 0) throw InputError("bulk_flow.outlet_patch: the mesh has no (non-empty) patch '" + opt_.outlet_patch + "'");
  if (!top) throw InputError("bulk_flow.top_patch: the mesh has no patch '" + opt_.top_patch + "'");

  nt_.Q = Q_full;
  nt_.B0 = opt_.B0_m;
  nt_.B1 = opt_.B_slope;
  Q_mesh_ = Q_full * sector;

  ExecSpace exec;
  Ustar_ = alloc("nt_flux", nf);
  Uout_ = ScalarField("granflow::kinematic::outlet_flux", nf);
  Um_ = alloc("masked_flux", nf);
  Ukin_ = ScalarField("granflow::kinematic::kinematic_flux", nf);
  Uav_ = ScalarField("granflow::kinematic::surface_flux", nf);
  Ub_ = ScalarField("granflow::kinematic::packed_flux", nf);
  UT_ = ScalarField("granflow::kinematic::transport_flux", nf);
  T_ = ScalarField("granflow::kinematic::transmissibility", nf);
  phi_ = ScalarField("granflow::kinematic::phi", nc);
  gdot_ = ScalarField("granflow::kinematic::shear_rate", nc);
  e_ = ScalarField("granflow::kinematic::column_surface", nc);
  z_bot_ = alloc("z_bot", nc);
  z_top_ = alloc("z_top", nc);
  lambda_ = alloc("outflow_cap", nc);
  mu_ = alloc("inflow_cap", nc);
  up_ = IndexView("granflow::kinematic::up", nc);
  down_ = IndexView("granflow::kinematic::down", nc);
  ptr_ = IndexView("granflow::kinematic::ptr", nc);
  tmp_ = IndexView("granflow::kinematic::tmp", nc);
  u_ = VecField("granflow::kinematic::cell_velocity", nc);
  region_ = Kokkos::View<int*, Layout, MemSpace>("granflow::kinematic::region", nc);
  state_ = Kokkos::View<int*, Layout, MemSpace>("granflow::kinematic::state", nc);
  open_ = Kokkos::View<int*, Layout, MemSpace>("granflow::kinematic::open", nf);

  // Outlet: the packed rate spread over the outlet faces by area (outward normal, so U > 0).
  {
    Real area = 0;
    auto a = mesh.face_area;
    Kokkos::parallel_reduce(
        GF_LABEL("kinematic_outlet_area"), CellPolicy(out->face_begin, out->face_end),
        KOKKOS_LAMBDA(const Index f, Real& s) { s += a(f); }, area);
    const Real q = Q_mesh_ / area;
    auto Uo = Uout_;
    Kokkos::parallel_for(
        GF_LABEL("kinematic_outlet_flux"), CellPolicy(out->face_begin, out->face_end),
        KOKKOS_LAMBDA(const Index f) { Uo(f) = q * a(f); });
    auto op = open_;
    Kokkos::parallel_for(
        GF_LABEL("kinematic_open_faces"), CellPolicy(top->face_begin, top->face_end),
        KOKKOS_LAMBDA(const Index f) { op(f) = 1; });
    // Spread at z = 0: the orifice radius squared, from the outlet area of the full circle.
    nt_.s0 = area / (M_PI * sector);
  }
  kernels::nt_face_flux(exec, mv_, nt_, Ustar_);
  kernels::nt_region(exec, mv_, nt_, opt_.flow_threshold, region_);
  kernels::column_geometry(exec, mv_, z_bot_, z_top_, up_, down_);
  {
    auto T = T_;
    MeshViews m = mv_;
    Kokkos::parallel_for(
        GF_LABEL("kinematic_transmissibility"), CellPolicy(0, m.n_interior_faces), KOKKOS_LAMBDA(const Index f) {
          T(f) = m.face_area(f) / kernels::face_normal_distance(m, f, m.face_cells(f, 0), m.face_cells(f, 1));
        });
  }
  kernels::diffusion_graph(exec, mesh.n_owned, mesh.n_interior_faces, mesh.cell_face_offsets, mesh.cell_faces,
                           mesh.face_cells, row_map_, entries_);
  values_ = Matrix::values_type::non_const_type("granflow::kinematic::values", entries_.extent(0));
  const Index no = mesh.n_owned;
  rhs_ = alloc("rhs", no);
  p_ = ScalarField("granflow::kinematic::pressure", no);
  r_ = alloc("cg_r", no);
  z_ = alloc("cg_z", no);
  d_ = alloc("cg_d", no);
  ad_ = alloc("cg_ad", no);
  inv_diag_ = alloc("cg_inv_diag", no);
}

std::size_t KinematicFlow::device_bytes() const {
  return sizeof(Real) * (Ustar_.span() * 9 + phi_.span() * 12 + u_.span() + values_.span()) +
         sizeof(Index) * (up_.span() * 4 + entries_.span() + row_map_.span()) + sizeof(int) * (3 * region_.span());
}

void KinematicFlow::cap_outflow(Real dt, Real theta, Real phi_room) {
  kernels::cap_outflow(ExecSpace(), mv_, dt, theta, phi_room, phi_, state_, lambda_, mu_, UT_);
}

Real KinematicFlow::bulk_rate() const { return kernels::bulk_rate_max(ExecSpace(), mv_, Ub_); }

FlowStats KinematicFlow::update(const ConstCellField& q) {
  ExecSpace exec;
  FlowStats st;
  kernels::cell_phi_field(exec, mesh_.n_local, q, phi_);
  kernels::classify_cells(exec, mv_, th_, phi_, region_, up_, open_, state_);
  kernels::masked_flux(exec, mv_, Ustar_, Uout_, state_, Um_);
  kernels::projection_rows(exec, mv_, row_map_, T_, Um_, state_, th_, phi_, opt_.density_relax_s, values_, rhs_,
                           inv_diag_, p_);
  {
    auto s = state_;
    Index nf = 0, ns = 0;
    Kokkos::parallel_reduce(
        GF_LABEL("kinematic_count"), CellPolicy(0, mesh_.n_owned),
        KOKKOS_LAMBDA(const Index c, Index& a, Index& b) {
          a += s(c) > 0 ? 1 : 0;
          b += s(c) == 2 ? 1 : 0;
        },
        nf, ns);
    st.flowing_cells = nf;
    st.surface_cells = ns;
  }
  // Jacobi-preconditioned CG, warm-started from the previous pressure (rows of cells that are
  // not unknowns are the identity with zero rhs, so they stay at 0).
  const Index no = mesh_.n_owned;
  Matrix A("granflow::kinematic::matrix", no, no, static_cast<Index>(entries_.extent(0)), values_, row_map_, entries_);
  const Real bnorm = KokkosBlas::nrm2(rhs_);
  if (!std::isfinite(bnorm)) throw NumericalError("kinematic projection: right-hand side is not finite");
  if (bnorm > 0) {
    Kokkos::deep_copy(r_, rhs_);
    KokkosSparse::spmv("N", -1.0, A, p_, 1.0, r_);
    Real rnorm = KokkosBlas::nrm2(r_);
    const Real target = opt_.cg_tolerance * bnorm;
    int it = 0;
    if (rnorm > target) {
      KokkosBlas::mult(0.0, z_, 1.0, inv_diag_, r_);
      Kokkos::deep_copy(d_, z_);
      Real rz = KokkosBlas::dot(r_, z_);
      while (rnorm > target && it < opt_.cg_max_iterations) {
        KokkosSparse::spmv("N", 1.0, A, d_, 0.0, ad_);
        const Real dad = KokkosBlas::dot(d_, ad_);
        if (!(dad > 0)) break;
        const Real alpha = rz / dad;
        KokkosBlas::axpby(alpha, d_, 1.0, p_);
        KokkosBlas::axpby(-alpha, ad_, 1.0, r_);
        rnorm = KokkosBlas::nrm2(r_);
        ++it;
        if (rnorm <= target) break;
        KokkosBlas::mult(0.0, z_, 1.0, inv_diag_, r_);
        const Real rz_new = KokkosBlas::dot(r_, z_);
        KokkosBlas::axpby(1.0, z_, rz_new / rz, d_);
        rz = rz_new;
      }
    }
    st.cg_iterations = it;
    st.cg_relative_residual = rnorm / bnorm;
    if (!(rnorm <= target)) {
      std::ostringstream os;
      os << "kinematic projection did not converge: relative residual " << st.cg_relative_residual << " after " << it
         << " CG iterations (tolerance " << opt_.cg_tolerance << ", " << st.flowing_cells
         << " flowing cells); a flowing region without a free surface makes the system singular";
      throw NumericalError(os.str());
    }
  } else {
    Kokkos::deep_copy(p_, 0.0);
  }
  // p_ has n_owned entries; projected_flux reads p only on flowing cells, which are owned here.
  kernels::projected_flux(exec, mv_, T_, Um_, p_, state_, Ukin_);
  st.max_divergence = kernels::max_flowing_divergence(exec, mv_, Ukin_, state_);
  kernels::column_surface(exec, mv_, th_, phi_, z_bot_, z_top_, up_, down_, ptr_, tmp_, e_);
  kernels::surface_flux(exec, mv_, th_, opt_.surface, phi_, z_bot_, z_top_, up_, e_, Uav_);
  KokkosBlas::update(1.0, Ukin_, 1.0, Uav_, 0.0, Ub_);
  kernels::transport_flux(exec, mv_, th_, phi_, Ub_, UT_);
  kernels::cell_velocity(exec, mv_, Ukin_, state_, u_);
  kernels::shear_rate(exec, mv_, u_, Uav_, opt_.surface.lateral_nz, gdot_);
  return st;
}

}  // namespace granflow
