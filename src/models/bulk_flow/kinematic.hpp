// The kinematic bulk-flow model of a flat-bottomed bin (DESIGN §5.1 level 1, `bulk_flow:
// kinematic`): outflow rate from Beverloo or prescribed; inside the flow region the
// Nedderman–Tüzün velocity field, projected (Poisson solve with Kokkos Kernels CG) so that the
// face fluxes are discretely divergence-free in full flowing cells; a flow/no-flow criterion that
// gives the stagnant zone; surface avalanches that hold the free surface at the angle of repose
// and settling of loose material. Works on any bin mesh with the z axis vertical (wedge, 3D
// cylinder, Gmsh), written over cells and faces.
//
// The material/air interface is the phi field itself: flowing material moves at the packing
// phi_flow with its donor's composition, so a partly filled cell drains before the cell below it
// stops being full (no numerical dilution of the interface).
#pragma once

#include <KokkosSparse_CrsMatrix.hpp>

#include "core/mesh.hpp"
#include "io/case.hpp"
#include "kernels/kinematic_flow.hpp"

namespace granflow {

struct KinematicOptions {
  // Nedderman–Tüzün kinematic constant B(z) = B0 + B1 z. B ~ 2-3 particle diameters
  // (Nedderman & Tüzün 1979; Tüzün & Nedderman 1979) [est]; Choi, Kudrolli & Bazant (2005) found
  // that it grows with height, hence B1.
  Real B0_m = 0.01;
  Real B_slope = 0.0;
  // Flow/no-flow criterion: material flows where w_NT >= eps w_NT(axis) at the same height
  // (Nedderman 1995 tracks the stagnant-zone boundary with the kinematic model) [est].
  Real flow_threshold = 0.01;
  Real repose_deg = 32.0;
  kernels::SurfaceParams surface;  // avalanche and settling speeds [est]
  std::string outlet_patch = "orifice";
  std::string top_patch = "top";
  Real cg_tolerance = 1e-8;  // relative residual of the projection
  // Full flowing cells that drifted from phi_flow by solver round-off are restored over this time.
  Real density_relax_s = 0.1;
  int cg_max_iterations = 5000;
};

// Beverloo et al. (1961): W = C rho_b sqrt(g) (D0 - k d)^2.5 [kg/s]; returns the volume rate
// W / rho_b [m^3/s]. Throws std::domain_error when D0 <= k d (the caller names the case keys).
Real beverloo_volume_rate(Real C, Real k, Real orifice_diameter, Real particle_diameter, Real g = 9.81);

// Reads `bulk_flow:` keys other than the outflow rate (see cases/paper_bin.yaml for the list).
KinematicOptions read_kinematic_options(const CaseNode& bulk_flow, Real d_mean, Real repose_deg);

struct FlowStats {
  int cg_iterations = 0;
  Real cg_relative_residual = 0;
  Real max_divergence = 0;  // |sum U| / sum |U| over full flowing cells
  Index flowing_cells = 0;
  Index surface_cells = 0;
};

class KinematicFlow {
 public:
  using Matrix = KokkosSparse::CrsMatrix<Real, Index, ExecSpace, void, Index>;

  // Q_full: volume rate of packed bulk for the full bin [m^3/s]; `sector` = mesh volume / full
  // bin volume (sin(a)/(2 pi) for a wedge of angle a, ~1 for a 3D mesh).
  KinematicFlow(const Mesh& mesh, KinematicOptions opt, Real phi_flow, Real Q_full, Real sector);

  // Recomputes every field below from the fractions q (cells x classes).
  FlowStats update(const ConstCellField& q);

  // Transport face flux [m^3/s] for granflow::Transport (packed flux scaled by phi_flow/phi_donor).
  const ScalarField& transport_flux() const { return UT_; }
  // Packed-bulk volume rates [m^3/s]: kinematic part and surface (avalanche + settling) part.
  const ScalarField& kinematic_flux() const { return Ukin_; }
  const ScalarField& surface_flux() const { return Uav_; }
  const ScalarField& shear_rate() const { return gdot_; }
  const VecField& cell_velocity() const { return u_; }
  const ScalarField& phi() const { return phi_; }
  // 0 stagnant/empty, 1 full flowing, 2 flowing at the free surface (as in kernels/kinematic_flow.hpp).
  const Kokkos::View<int*, Layout, MemSpace>& state() const { return state_; }
  const ScalarField& column_surface() const { return e_; }
  // Caps the transport flux for a step of dt (see kernels::cap_outflow); call after update().
  void cap_outflow(Real dt, Real theta, Real phi_room);
  // Largest packed-bulk rate per volume [1/s] (bulk CFL: dt <= cfl / rate).
  Real bulk_rate() const;
  Real outlet_rate() const { return Q_mesh_; }  // packed m^3/s through the mesh's outlet
  const KinematicOptions& options() const { return opt_; }
  const kernels::FlowThresholds& thresholds() const { return th_; }
  std::size_t device_bytes() const;

 private:
  const Mesh& mesh_;
  MeshViews mv_;
  KinematicOptions opt_;
  kernels::FlowThresholds th_;
  kernels::NTParams nt_;
  Real Q_mesh_ = 0;
  ScalarField Ustar_, Uout_, Um_, Ukin_, Uav_, Ub_, UT_, T_;
  ScalarField phi_, gdot_, e_, z_bot_, z_top_, lambda_, mu_;
  IndexView up_, down_, ptr_, tmp_;
  VecField u_;
  Kokkos::View<int*, Layout, MemSpace> region_, state_, open_;
  Matrix::row_map_type::non_const_type row_map_;
  Matrix::index_type::non_const_type entries_;
  Matrix::values_type::non_const_type values_;
  ScalarField rhs_, p_, r_, z_, d_, ad_, inv_diag_;
};

}  // namespace granflow
