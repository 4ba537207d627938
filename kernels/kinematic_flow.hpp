// Kernels of the kinematic bulk-flow model of a flat-bottomed bin (DESIGN §5.1, level 1): the
// Nedderman–Tüzün face fluxes, the flowing/stagnant classification, the projection system that
// makes the face fluxes discretely divergence-free in full flowing cells, the surface (avalanche)
// and settling fluxes, the cell velocity and the shear rate. Gravity is along -z and the bin axis
// is the z axis (x = y = 0), as for every bin mesh the framework generates or reads.
//
// Cell states: 0 = no kinematic flow (stagnant or empty), 1 = full flowing cell (unknown of the
// projection, exactly divergence-free), 2 = flowing cell at the free surface (partly filled, or
// full with an empty cell or the open top right above it): p = 0 there, it is the material's
// source. A full cell under a partly filled one stays an unknown: otherwise it would drain too
// and the free surface would smear downwards one layer per step.
#pragma once

#include "kernels/mesh_views.hpp"

namespace granflow::kernels {

// Nedderman–Tüzün (1979) similarity solution for a point sink of strength Q (full-bin volume rate)
// at the orifice: w = Q/(pi s) exp(-r^2/s) downwards, u_r = B(z) dw/dr, with
// s(z) = s0 + 4 int_0^z B dz' = s0 + 4 (B0 z + B1 z^2 / 2), B(z) = B0 + B1 z. It satisfies
// dw/dz = B lap_h w exactly for any B(z) (the continuity equation of the kinematic model).
struct NTParams {
  Real Q = 0;   // m^3/s over the full circle
  Real B0 = 0;  // m
  Real B1 = 0;  // dB/dz, dimensionless
  Real s0 = 0;  // m^2, spread at z = 0 (orifice radius squared)
};

KOKKOS_INLINE_FUNCTION Real nt_spread(const NTParams& p, Real z) {
  const Real zz = z > 0 ? z : 0.0;
  return p.s0 + 4.0 * (p.B0 * zz + 0.5 * p.B1 * zz * zz);
}

KOKKOS_INLINE_FUNCTION void nt_velocity(const NTParams& p, Real x, Real y, Real z, Real u[3]) {
  const Real s = nt_spread(p, z);
  const Real r2 = x * x + y * y;
  const Real w = p.Q / (3.14159265358979323846 * s) * math::exp(-r2 / s);
  const Real B = p.B0 + p.B1 * (z > 0 ? z : 0.0);
  const Real ur_over_r = -2.0 * B * w / s;  // B dw/dr / r
  u[0] = ur_over_r * x;
  u[1] = ur_over_r * y;
  u[2] = -w;
}

// U*(f) = A_f u_NT(x_f).n_f on every face.
inline void nt_face_flux(const ExecSpace& exec, const MeshViews& m, const NTParams p, const ScalarField& Ustar) {
  Kokkos::parallel_for(
      GF_LABEL("kinematic_nt_face_flux"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_faces),
      KOKKOS_LAMBDA(const Index f) {
        Real u[3];
        nt_velocity(p, m.face_centroid(f, 0), m.face_centroid(f, 1), m.face_centroid(f, 2), u);
        Ustar(f) = m.face_area(f) * (u[0] * m.face_normal(f, 0) + u[1] * m.face_normal(f, 1) + u[2] * m.face_normal(f, 2));
      });
}

// Static flow region of the kinematic model: w_NT >= eps w_NT(axis) at the same height, i.e.
// r^2 <= s(z) ln(1/eps). Material outside it moves only when the free surface reaches it.
inline void nt_region(const ExecSpace& exec, const MeshViews& m, const NTParams p, Real eps,
                      const Kokkos::View<int*, Layout, MemSpace>& region) {
  const Real l = -math::log(eps);
  Kokkos::parallel_for(
      GF_LABEL("kinematic_nt_region"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_local), KOKKOS_LAMBDA(const Index c) {
        const Real x = m.cell_centroid(c, 0), y = m.cell_centroid(c, 1), z = m.cell_centroid(c, 2);
        region(c) = (x * x + y * y) <= nt_spread(p, z) * l ? 1 : 0;
      });
}

// Per-cell vertical extent and the neighbours straight above/below (across the face whose
// outward normal is most nearly +z / -z, |n_z| >= 0.5; -1 if none).
inline void column_geometry(const ExecSpace& exec, const MeshViews& m, const ScalarField& z_bot, const ScalarField& z_top,
                            const IndexView& up, const IndexView& down) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_column_geometry"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_local),
      KOKKOS_LAMBDA(const Index c) {
        Real lo = 1e300, hi = -1e300, best_up = 0.5, best_dn = -0.5;
        Index u = -1, d = -1;
        for (Index j = off(c); j < off(c + 1); ++j) {
          const Index f = cf(j);
          const Real zf = m.face_centroid(f, 2);
          lo = math::min(lo, zf);
          hi = math::max(hi, zf);
          const Index nb = fc(f, 0) == c ? fc(f, 1) : fc(f, 0);
          if (nb < 0) continue;
          const Real nz = sg(j) * m.face_normal(f, 2);
          if (nz >= best_up) { best_up = nz; u = nb; }
          if (nz <= best_dn) { best_dn = nz; d = nb; }
        }
        z_bot(c) = lo;
        z_top(c) = hi;
        up(c) = u;
        down(c) = d;
      });
}

KOKKOS_INLINE_FUNCTION Real cell_phi(const ConstCellField& q, Index c) {
  Real s = 0;
  for (Index k = 0; k < static_cast<Index>(q.extent(1)); ++k) s += q(c, k);
  return s;
}

// phi per cell.
inline void cell_phi_field(const ExecSpace& exec, Index n, const ConstCellField& q, const ScalarField& phi) {
  Kokkos::parallel_for(
      GF_LABEL("kinematic_phi"), Kokkos::RangePolicy<ExecSpace>(exec, 0, n),
      KOKKOS_LAMBDA(const Index c) { phi(c) = cell_phi(q, c); });
}

struct FlowThresholds {
  Real phi_flow = 0.64;  // packing of flowing / settled material
  Real phi_full = 0.64;  // phi >= this counts as full
  Real phi_min = 1e-9;   // phi <= this counts as empty
};

// state(c) as described at the top. open(f) = 1 on boundary faces open to air (the top patch).
inline void classify_cells(const ExecSpace& exec, const MeshViews& m, const FlowThresholds th,
                           const ConstScalarField& phi, const Kokkos::View<const int*, Layout, MemSpace>& region,
                           const ConstIndexView& up, const Kokkos::View<const int*, Layout, MemSpace>& open,
                           const Kokkos::View<int*, Layout, MemSpace>& state) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  const Index nint = m.n_interior_faces;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_classify"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_local), KOKKOS_LAMBDA(const Index c) {
        if (!region(c) || phi(c) <= th.phi_min) {
          state(c) = 0;
          return;
        }
        bool surface = phi(c) < th.phi_full;
        if (!surface && up(c) >= 0 && phi(up(c)) <= th.phi_min) surface = true;  // air right above
        if (!surface)
          for (Index j = off(c); j < off(c + 1); ++j) {
            const Index f = cf(j);
            if (f >= nint && open(f) && sg(j) * m.face_normal(f, 2) > 0.3) surface = true;
          }
        state(c) = surface ? 2 : 1;
      });
}

// Masked target flux: U* on interior faces joining two full flowing cells, the prescribed outlet flux
// on outlet faces of flowing cells, zero elsewhere (walls, stagnant boundary, air).
inline void masked_flux(const ExecSpace& exec, const MeshViews& m, const ConstScalarField& Ustar,
                        const ConstScalarField& Uout, const Kokkos::View<const int*, Layout, MemSpace>& state,
                        const ScalarField& Um) {
  auto fc = m.face_cells;
  const Index nint = m.n_interior_faces;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_masked_flux"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_faces), KOKKOS_LAMBDA(const Index f) {
        const Index a = fc(f, 0);
        // Faces touching a surface cell carry only the pressure-driven flux: with p = 0 there and
        // suction (p <= 0) in the full cells, a partly filled cell then only ever gives material
        // to the full ones and cannot be overfilled by the kinematic field.
        if (f < nint)
          Um(f) = (state(a) == 1 && state(fc(f, 1)) == 1) ? Ustar(f) : 0.0;
        else
          Um(f) = state(a) > 0 ? Uout(f) : 0.0;
      });
}

// Projection system rows (graph from diffusion_graph: diagonal first, then one entry per interior
// face of the cell in CSR order). Unknown rows: sum_f T_f (p_c - p_nb) = -div(Um)_c + correction,
// with p = 0 in surface cells; every other row is the identity with a zero right-hand side.
template <class RowMap, class Values>
inline void projection_rows(const ExecSpace& exec, const MeshViews& m, const RowMap& row_map,
                            const ConstScalarField& T, const ConstScalarField& Um,
                            const Kokkos::View<const int*, Layout, MemSpace>& state, const FlowThresholds th,
                            const ConstScalarField& phi, Real relax_time, const Values& values,
                            const ScalarField& rhs, const ScalarField& inv_diag, const ScalarField& p) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  auto fc = m.face_cells;
  const Index nint = m.n_interior_faces;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_projection_rows"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c) {
        auto e = row_map(c);
        const bool unknown = state(c) == 1;
        Real diag = 0, div = 0;
        const auto e0 = e++;
        for (Index j = off(c); j < off(c + 1); ++j) {
          const Index f = cf(j);
          div += sg(j) * Um(f);
          if (f >= nint) continue;
          const Index nb = fc(f, 0) == c ? fc(f, 1) : fc(f, 0);
          Real v = 0;
          if (unknown && state(nb) > 0) {
            diag += T(f);
            if (state(nb) == 1) v = -T(f);
          }
          values(e++) = v;
        }
        // A full cell cut off from every flowing neighbour carries no flux: identity row.
        const bool row = unknown && diag > 0;
        // Density correction: a full cell that drifted from phi_flow (solver round-off) is given
        // the net inflow that restores it within `relax_time`.
        const Real corr = row ? (th.phi_flow - phi(c)) / th.phi_flow * m.cell_volume(c) / relax_time : 0.0;
        values(e0) = row ? diag : 1.0;
        inv_diag(c) = row ? 1.0 / diag : 1.0;
        rhs(c) = row ? -div + corr : 0.0;
        if (!row) p(c) = 0.0;
      });
}

// U_kin(f) = Um(f) - T_f (p_B - p_A) on interior faces between flowing cells.
inline void projected_flux(const ExecSpace& exec, const MeshViews& m, const ConstScalarField& T,
                           const ConstScalarField& Um, const ConstScalarField& p,
                           const Kokkos::View<const int*, Layout, MemSpace>& state, const ScalarField& Ukin) {
  auto fc = m.face_cells;
  const Index nint = m.n_interior_faces;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_projected_flux"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_faces),
      KOKKOS_LAMBDA(const Index f) {
        Real u = Um(f);
        if (f < nint) {
          const Index a = fc(f, 0), b = fc(f, 1);
          if (state(a) > 0 && state(b) > 0) u -= T(f) * (p(b) - p(a));
        }
        Ukin(f) = u;
      });
}

// Largest |sum_f sign U| / (sum_f |U|) over the full flowing cells: the discrete divergence.
inline Real max_flowing_divergence(const ExecSpace& exec, const MeshViews& m, const ConstScalarField& U,
                                   const Kokkos::View<const int*, Layout, MemSpace>& state) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  Real r = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("kinematic_divergence"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c, Real& acc) {
        if (state(c) != 1) return;
        Real s = 0, a = 0;
        for (Index j = off(c); j < off(c + 1); ++j) {
          s += sg(j) * U(cf(j));
          a += math::fabs(U(cf(j)));
        }
        const Real x = a > 0 ? math::fabs(s) / a : 0.0;
        if (x > acc) acc = x;
      },
      Kokkos::Max<Real>(r));
  return r;
}

// Free-surface height of the column through each cell: the material top z_bot + min(1,
// phi/phi_flow) h (settled material rests at the bottom of a cell) of the topmost cell of the
// contiguous material above a non-empty cell, or of the first non-empty cell below an empty one
// (the floor if none). Pointer jumping; `ptr` and `tmp` are work arrays. Returns the sweeps.
inline int column_surface(const ExecSpace& exec, const MeshViews& m, const FlowThresholds th, const ConstScalarField& phi,
                          const ConstScalarField& z_bot, const ConstScalarField& z_top, const ConstIndexView& up,
                          const ConstIndexView& down, const IndexView& ptr, const IndexView& tmp, const ScalarField& e) {
  const Index n = m.n_local;
  // Empty cells follow `down` to the first non-empty cell; non-empty cells follow `up` while the
  // cell above has material, to the top of their contiguous material column.
  Kokkos::parallel_for(
      GF_LABEL("kinematic_column_init"), Kokkos::RangePolicy<ExecSpace>(exec, 0, n), KOKKOS_LAMBDA(const Index c) {
        if (phi(c) <= th.phi_min)
          ptr(c) = down(c) >= 0 ? down(c) : c;
        else
          ptr(c) = (up(c) >= 0 && phi(up(c)) > th.phi_min) ? up(c) : c;
      });
  int sweeps = 0;
  IndexView a = ptr, b = tmp;
  for (; sweeps < 64; ++sweeps) {
    int changed = 0;
    Kokkos::parallel_reduce(
        GF_LABEL("kinematic_column_jump"), Kokkos::RangePolicy<ExecSpace>(exec, 0, n),
        KOKKOS_LAMBDA(const Index c, int& ch) {
          const Index nx = a(a(c));
          b(c) = nx;
          if (nx != a(c)) ch = 1;
        },
        Kokkos::Max<int>(changed));
    IndexView t = a;
    a = b;
    b = t;
    if (!changed) break;
  }
  Kokkos::parallel_for(
      GF_LABEL("kinematic_column_height"), Kokkos::RangePolicy<ExecSpace>(exec, 0, n), KOKKOS_LAMBDA(const Index c) {
        const Index t = a(c);
        const Real fill = math::min(1.0, phi(t) / th.phi_flow);
        e(c) = z_bot(t) + (phi(t) <= th.phi_min ? 0.0 : fill) * (z_top(t) - z_bot(t));
      });
  return sweeps;
}

struct SurfaceParams {
  Real tan_repose = 0.6249;  // tan(32 deg)
  Real relax_tan = 0.05;     // excess slope (tan) at which the avalanche runs at full speed
  Real avalanche_speed = 0.5;  // m/s
  Real settle_speed = 1.0;     // m/s
  Real lateral_nz = 0.5;       // |n_z| below this: a side face; above: a floor/ceiling face
};

// Surface avalanche and settling, as packed-bulk volume rates [m^3/s] owner -> neighbour.
//  - settling (floor faces): material above a cell that is not full falls into it.
//  - avalanche (side faces): a material cell D spills into a side neighbour R that is not full
//    when the free-surface slope between their columns, (e_D - e_R)/d_h, exceeds tan(theta_r);
//    every cell of a steep face spills at once (a collapsing cliff, a surface layer thicker than
//    one cell), the rate grows linearly with the excess up to `relax_tan` and fades as R fills.
inline void surface_flux(const ExecSpace& exec, const MeshViews& m, const FlowThresholds th, const SurfaceParams sp,
                         const ConstScalarField& phi, const ConstScalarField& z_bot, const ConstScalarField& z_top,
                         const ConstIndexView& up, const ConstScalarField& e, const ScalarField& Uav) {
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_surface_flux"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_faces), KOKKOS_LAMBDA(const Index f) {
        Uav(f) = 0.0;
        if (f >= m.n_interior_faces) return;
        const Index A = fc(f, 0), B = fc(f, 1);
        const Real nz = m.face_normal(f, 2);
        const Real af = m.face_area(f);
        if (math::fabs(nz) >= sp.lateral_nz) {
          const Index hi = nz < 0 ? A : B, lo = nz < 0 ? B : A;  // normal A->B points down: A is above
          if (phi(hi) > th.phi_min && phi(lo) < th.phi_full) {
            const Real rate = af * sp.settle_speed * math::min(1.0, phi(hi) / th.phi_flow) *
                              math::max(0.0, 1.0 - phi(lo) / th.phi_flow);
            Uav(f) = hi == A ? rate : -rate;
          }
          return;
        }
        Real dh2 = 0;
        for (int d = 0; d < 2; ++d) {
          const Real x = m.cell_centroid(B, d) - m.cell_centroid(A, d);
          dh2 += x * x;
        }
        const Real dh = math::sqrt(dh2);
        if (dh <= 0) return;
        Real flux = 0;
        for (int side = 0; side < 2; ++side) {
          const Index D = side == 0 ? A : B, R = side == 0 ? B : A;
          if (phi(D) <= th.phi_min || phi(R) >= th.phi_full) continue;
          const Real excess = (e(D) - e(R)) / dh - sp.tan_repose;
          if (excess <= 0) continue;
          const Real rate = af * sp.avalanche_speed * math::min(1.0, excess / sp.relax_tan) *
                            math::min(1.0, phi(D) / th.phi_flow) * math::max(0.0, 1.0 - phi(R) / th.phi_flow);
          flux += side == 0 ? rate : -rate;
        }
        Uav(f) = flux;
      });
}

// Transport flux from the packed-bulk rate Ub: material moves at the packing phi_flow with the
// donor's composition, so U_T = Ub phi_flow / phi_donor (zero out of empty cells). Boundary faces
// take their owner as donor.
inline void transport_flux(const ExecSpace& exec, const MeshViews& m, const FlowThresholds th, const ConstScalarField& phi,
                           const ConstScalarField& Ub, const ScalarField& UT) {
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_transport_flux"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_faces),
      KOKKOS_LAMBDA(const Index f) {
        const Real u = Ub(f);
        const Index d = (u >= 0 || fc(f, 1) < 0) ? fc(f, 0) : fc(f, 1);
        const Real pd = phi(d);
        UT(f) = pd > th.phi_min ? u * th.phi_flow / pd : 0.0;
      });
}

// Caps what any cell gives up through the transport flux in one step of length dt at the
// fraction theta of its content: Sigma_out U_T <= theta V / dt (solids out = U_T phi_donor). A
// draining cell then empties geometrically and never exactly, so no class goes negative by
// round-off and the transport's positivity limiter stays a safety net. Full cells within the
// bulk CFL (cfl <= theta) are untouched, so the divergence-free field is kept.
// Cells that are not full flowing cells (surface, stagnant) also take in at most theta of their
// room (phi_room - phi) V per step: their inflow is only surface flux, never the kinematic field,
// so capping it leaves the divergence-free field alone and keeps the packing limit without the
// transport's limiter having to iterate through the full material.
inline void cap_outflow(const ExecSpace& exec, const MeshViews& m, Real dt, Real theta, Real phi_room,
                        const ConstScalarField& phi, const Kokkos::View<const int*, Layout, MemSpace>& state,
                        const ScalarField& lambda, const ScalarField& mu, const ScalarField& UT) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_cap_rate"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_local), KOKKOS_LAMBDA(const Index c) {
        Real out = 0, in = 0;
        for (Index j = off(c); j < off(c + 1); ++j) {
          const Index f = cf(j);
          const Real v = sg(j) * UT(f);
          if (v > 0) {
            out += v;
          } else if (v < 0) {
            const Index nb = fc(f, 0) == c ? fc(f, 1) : fc(f, 0);
            if (nb >= 0) in -= v * phi(nb);
          }
        }
        const Real lim = theta * m.cell_volume(c) / dt;
        lambda(c) = out > lim ? lim / out : 1.0;
        const Real room = theta * math::max(phi_room - phi(c), 0.0) * m.cell_volume(c) / dt;
        mu(c) = (state(c) != 1 && in > room) ? room / in : 1.0;
      });
  Kokkos::parallel_for(
      GF_LABEL("kinematic_cap_apply"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_faces), KOKKOS_LAMBDA(const Index f) {
        const Real u = UT(f);
        const bool fwd = u >= 0 || fc(f, 1) < 0;
        const Index d = fwd ? fc(f, 0) : fc(f, 1);
        const Index r = fwd ? fc(f, 1) : fc(f, 0);
        UT(f) = u * lambda(d) * (r >= 0 ? mu(r) : 1.0);
      });
}

// Cell velocity from the face fluxes, u_c = (1/V) sum_f sign U_f (x_f - x_c) (exact for a uniform
// field on a closed cell), zero outside flowing cells.
inline void cell_velocity(const ExecSpace& exec, const MeshViews& m, const ConstScalarField& U,
                          const Kokkos::View<const int*, Layout, MemSpace>& state, const VecField& u) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_cell_velocity"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_local),
      KOKKOS_LAMBDA(const Index c) {
        Real v[3] = {0, 0, 0};
        if (state(c) > 0)
          for (Index j = off(c); j < off(c + 1); ++j) {
            const Index f = cf(j);
            for (int d = 0; d < 3; ++d) v[d] += sg(j) * U(f) * (m.face_centroid(f, d) - m.cell_centroid(c, d));
          }
        for (int d = 0; d < 3; ++d) u(c, d) = v[d] / m.cell_volume(c);
      });
}

// gdot = sqrt(2 D:D) from a Green–Gauss gradient of the cell velocity (face value: the mean of
// the two cells; boundary faces: the owner's tangential velocity, i.e. slip walls and symmetry),
// then max with the surface-flow shear rate sum_side |Uav| / (2 V) (one-cell-thick surface layer).
inline void shear_rate(const ExecSpace& exec, const MeshViews& m, const ConstVecField& u, const ConstScalarField& Uav,
                       Real lateral_nz, const ScalarField& gdot) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_shear_rate"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_owned), KOKKOS_LAMBDA(const Index c) {
        Real g[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
        Real av = 0;
        for (Index j = off(c); j < off(c + 1); ++j) {
          const Index f = cf(j);
          const Index nb = fc(f, 0) == c ? fc(f, 1) : fc(f, 0);
          Real n[3], uf[3];
          for (int d = 0; d < 3; ++d) n[d] = sg(j) * m.face_normal(f, d);
          if (nb >= 0) {
            for (int d = 0; d < 3; ++d) uf[d] = 0.5 * (u(c, d) + u(nb, d));
            if (math::fabs(n[2]) < lateral_nz) av += math::fabs(Uav(f));
          } else {
            const Real un = u(c, 0) * n[0] + u(c, 1) * n[1] + u(c, 2) * n[2];
            for (int d = 0; d < 3; ++d) uf[d] = u(c, d) - un * n[d];
          }
          const Real a = m.face_area(f);
          for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 3; ++k) g[i][k] += uf[i] * n[k] * a;  // g[i][k] = d u_i / d x_k * V
        }
        const Real iv = 1.0 / m.cell_volume(c);
        Real dd = 0;
        for (int i = 0; i < 3; ++i)
          for (int k = 0; k < 3; ++k) {
            const Real s = 0.5 * (g[i][k] + g[k][i]) * iv;
            dd += s * s;
          }
        gdot(c) = math::max(math::sqrt(2.0 * dd), 0.5 * av * iv);
      });
}

// Largest packed outflow rate per unit volume, sum_out |Ub| / V [1/s], for the bulk CFL.
inline Real bulk_rate_max(const ExecSpace& exec, const MeshViews& m, const ConstScalarField& Ub) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  Real r = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("kinematic_bulk_rate"), Kokkos::RangePolicy<ExecSpace>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c, Real& acc) {
        Real out = 0, in = 0;
        for (Index j = off(c); j < off(c + 1); ++j) {
          const Real v = sg(j) * Ub(cf(j));
          if (v > 0) out += v; else in -= v;
        }
        const Real x = math::max(out, in) / m.cell_volume(c);
        if (x > acc) acc = x;
      },
      Kokkos::Max<Real>(r));
  return r;
}

}  // namespace granflow::kernels
