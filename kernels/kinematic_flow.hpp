// SPDX-License-Identifier: BSD-3-Clause
// Kernels of the kinematic bulk-flow model of a flat-bottomed bin in core flow (src/README.md,
// level 1). Gravity is along -z and the bin axis is the z axis (x = y = 0), as for every bin mesh
// the framework generates or reads; the mesh is layered (every cell has a neighbour straight above
// / below, the wedge, the 3D O-grid and extruded Gmsh bins).
//
// The model (the classic core-flow picture, Nedderman 1992 ch. 10):
//  - the flowing channel: the columns of cells above the orifice. Each column carries a constant
//    downward solids rate q_col (the Nedderman–Tüzün profile at the orifice, w ~ exp(-r^2/s0),
//    normalised to the prescribed outlet rate), so a full channel cell receives exactly what it
//    gives: the field is discretely divergence-free in full material;
//  - everything else is stagnant unless the free surface moves it: an avalanche carries material
//    across a side face from a column whose free surface is higher than its neighbour's by more
//    than tan(theta_r) times their distance, and material above a cell that is not full settles
//    into it. Every cell of a steep face spills (a collapsing cliff), so the surface layer is as
//    thick as the cliff, not one cell.
// All of it is face fluxes of solids volume [m^3/s], built once per step of length dt with
// per-cell budgets so that the transport's bound-preserving limiter never has to act:
//  - a cell gives at most theta of its content per step (surface outflow first, at most theta/2
//    of a channel cell, the channel flux gets the rest),
//  - a cell takes in through surface fluxes at most its room to phi_flow (half of it in a
//    channel cell), and the channel flux into a channel cell is capped by what that cell passes
//    on plus its remaining room, column by column from the orifice upwards.
// Hence 0 < f_i and phi <= phi_flow < phi_max hold by construction (no clipping anywhere).
#pragma once

#include <vector>

#include "core/constants.hpp"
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
  const Real w = p.Q / (kPi * s) * math::exp(-r2 / s);
  const Real B = p.B0 + p.B1 * (z > 0 ? z : 0.0);
  const Real ur_over_r = -2.0 * B * w / s;  // B dw/dr / r
  u[0] = ur_over_r * x;
  u[1] = ur_over_r * y;
  u[2] = -w;
}

// U*(f) = A_f u_NT(x_f).n_f on every face.
template <class E>
inline void nt_face_flux(const E& exec, const MeshViewsIn<MemOf<E>>& m, const NTParams p, const ScalarFieldIn<MemOf<E>>& Ustar) {
  Kokkos::parallel_for(
      GF_LABEL("kinematic_nt_face_flux"), Kokkos::RangePolicy<E>(exec, 0, m.n_faces),
      KOKKOS_LAMBDA(const Index f) {
        Real u[3];
        nt_velocity(p, m.face_centroid(f, 0), m.face_centroid(f, 1), m.face_centroid(f, 2), u);
        Ustar(f) = m.face_area(f) * (u[0] * m.face_normal(f, 0) + u[1] * m.face_normal(f, 1) + u[2] * m.face_normal(f, 2));
      });
}

// Static flow region of the kinematic model: w_NT >= eps w_NT(axis) at the same height, i.e.
// r^2 <= s(z) ln(1/eps). Material outside it moves only when the free surface reaches it.
template <class E>
inline void nt_region(const E& exec, const MeshViewsIn<MemOf<E>>& m, const NTParams p, Real eps,
                      const Kokkos::View<int*, Layout, MemOf<E>>& region) {
  const Real l = -math::log(eps);
  Kokkos::parallel_for(
      GF_LABEL("kinematic_nt_region"), Kokkos::RangePolicy<E>(exec, 0, m.n_local), KOKKOS_LAMBDA(const Index c) {
        const Real x = m.cell_centroid(c, 0), y = m.cell_centroid(c, 1), z = m.cell_centroid(c, 2);
        region(c) = (x * x + y * y) <= nt_spread(p, z) * l ? 1 : 0;
      });
}

// Per-cell vertical extent and the neighbours straight above/below (across the face whose
// outward normal is most nearly +z / -z, |n_z| >= 0.5; -1 if none).
template <class E>
inline void column_geometry(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ScalarFieldIn<MemOf<E>>& z_bot, const ScalarFieldIn<MemOf<E>>& z_top,
                            const IndexViewIn<MemOf<E>>& up, const IndexViewIn<MemOf<E>>& down) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_column_geometry"), Kokkos::RangePolicy<E>(exec, 0, m.n_local),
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

template <class QV>
KOKKOS_INLINE_FUNCTION Real cell_phi(const QV& q, Index c) {
  Real s = 0;
  for (Index k = 0; k < static_cast<Index>(q.extent(1)); ++k) s += q(c, k);
  return s;
}

// phi per cell.
template <class E>
inline void cell_phi_field(const E& exec, Index n, const ConstCellFieldIn<MemOf<E>>& q, const ScalarFieldIn<MemOf<E>>& phi) {
  Kokkos::parallel_for(
      GF_LABEL("kinematic_phi"), Kokkos::RangePolicy<E>(exec, 0, n),
      KOKKOS_LAMBDA(const Index c) { phi(c) = cell_phi(q, c); });
}

struct FlowThresholds {
  Real phi_flow = 0.64;  // packing of flowing / settled material
  Real phi_full = 0.64;  // phi >= this counts as full
  Real phi_min = 1e-9;   // phi <= this counts as empty
};

// Free-surface height of the column through each cell: the material top z_bot + min(1,
// phi/phi_flow) h (settled material rests at the bottom of a cell) of the topmost cell of the
// contiguous material above a non-empty cell, or of the first non-empty cell below an empty one
// (the floor if none). Pointer jumping; `ptr` and `tmp` are work arrays. Returns the sweeps.
template <class E>
inline int column_surface(const E& exec, const MeshViewsIn<MemOf<E>>& m, const FlowThresholds th, const ConstScalarFieldIn<MemOf<E>>& phi,
                          const ConstScalarFieldIn<MemOf<E>>& z_bot, const ConstScalarFieldIn<MemOf<E>>& z_top, const ConstIndexViewIn<MemOf<E>>& up,
                          const ConstIndexViewIn<MemOf<E>>& down, const IndexViewIn<MemOf<E>>& ptr, const IndexViewIn<MemOf<E>>& tmp, const ScalarFieldIn<MemOf<E>>& e) {
  const Index n = m.n_local;
  // Empty cells follow `down` to the first non-empty cell; non-empty cells follow `up` while the
  // cell above has material, to the top of their contiguous material column.
  Kokkos::parallel_for(
      GF_LABEL("kinematic_column_init"), Kokkos::RangePolicy<E>(exec, 0, n), KOKKOS_LAMBDA(const Index c) {
        if (phi(c) <= th.phi_min)
          ptr(c) = down(c) >= 0 ? down(c) : c;
        else
          ptr(c) = (up(c) >= 0 && phi(up(c)) > th.phi_min) ? up(c) : c;
      });
  int sweeps = 0;
  IndexViewIn<MemOf<E>> a = ptr, b = tmp;
  for (; sweeps < 64; ++sweeps) {
    int changed = 0;
    Kokkos::parallel_reduce(
        GF_LABEL("kinematic_column_jump"), Kokkos::RangePolicy<E>(exec, 0, n),
        KOKKOS_LAMBDA(const Index c, int& ch) {
          const Index nx = a(a(c));
          b(c) = nx;
          if (nx != a(c)) ch = 1;
        },
        Kokkos::Max<int>(changed));
    IndexViewIn<MemOf<E>> t = a;
    a = b;
    b = t;
    if (!changed) break;
  }
  Kokkos::parallel_for(
      GF_LABEL("kinematic_column_height"), Kokkos::RangePolicy<E>(exec, 0, n), KOKKOS_LAMBDA(const Index c) {
        const Index t = a(c);
        const Real fill = math::min(1.0, phi(t) / th.phi_flow);
        e(c) = z_bot(t) + (phi(t) <= th.phi_min ? 0.0 : fill) * (z_top(t) - z_bot(t));
      });
  return sweeps;
}


// Free surface of each cell column as the settled material height: e = z_bot(bottom cell) +
// sum over the column of min(1, phi/phi_flow) h (material falling down the channel or hanging
// above a gap counts with what it would fill), one thread per column (cells bottom-up in
// all_cells, columns delimited by all_off). Written to every cell of the column and to height(k).
template <class E>
inline void column_height(const E& exec, const FlowThresholds th, const ConstIndexViewIn<MemOf<E>>& all_off,
                          const ConstIndexViewIn<MemOf<E>>& all_cells, const ConstScalarFieldIn<MemOf<E>>& phi, const ConstScalarFieldIn<MemOf<E>>& z_bot,
                          const ConstScalarFieldIn<MemOf<E>>& z_top, const ScalarFieldIn<MemOf<E>>& height, const ScalarFieldIn<MemOf<E>>& e) {
  const Index ncol = static_cast<Index>(all_off.extent(0)) - 1;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_column_height"), Kokkos::RangePolicy<E>(exec, 0, ncol), KOKKOS_LAMBDA(const Index k) {
        const Index b = all_off(k), t = all_off(k + 1);
        if (b == t) return;
        Real h = z_bot(all_cells(b));
        for (Index i = b; i < t; ++i) {
          const Index c = all_cells(i);
          h += math::min(1.0, phi(c) / th.phi_flow) * (z_top(c) - z_bot(c));
        }
        for (Index i = b; i < t; ++i) e(all_cells(i)) = h;
        height(k) = h;
      });
}

// Repose envelope of the column free surfaces: env(k) = min(e(k), env(parent(k)) + s(k) d(k))
// with d(k) the horizontal distance to the parent column (the neighbour column one step nearer the
// channel or, inside the channel, nearer the axis; s = tan_r outside the channel, 0 inside; the
// axis columns are the roots, env = e). It is the lowest surface that the downstream
// surface lets column k stand at: material above it avalanches towards the channel. Columns are
// processed level by level from the roots (lvl_cols sorted by tree depth, level L in
// lvl_off(L)..lvl_off(L+1)); e(k) = height(k), the column heights of column_height.
// One launch for all levels: a single team walks the levels in order, its threads sharing each
// level's columns, with a team barrier between levels (a level reads only the levels before it),
// so every env(k) is the same expression of the same values as with one launch per level.
template <class E>
inline void repose_envelope(const E& exec, const ConstScalarFieldIn<MemOf<E>>& col_tan, const ConstIndexViewIn<MemOf<E>>& lvl_off,
                            const ConstIndexViewIn<MemOf<E>>& lvl_cols, const ConstIndexViewIn<MemOf<E>>& col_parent,
                            const ConstScalarFieldIn<MemOf<E>>& col_dist, const ConstScalarFieldIn<MemOf<E>>& height, const ScalarFieldIn<MemOf<E>>& env) {
  using Team = Kokkos::TeamPolicy<E>;
  const Index n_levels = static_cast<Index>(lvl_off.extent(0)) - 1;
  if (n_levels <= 0) return;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_repose_envelope"), Team(exec, 1, Kokkos::AUTO), KOKKOS_LAMBDA(const typename Team::member_type& t) {
        for (Index L = 0; L < n_levels; ++L) {
          Kokkos::parallel_for(Kokkos::TeamThreadRange(t, lvl_off(L), lvl_off(L + 1)), [&](const Index i) {
            const Index k = lvl_cols(i);
            const Real ek = height(k);
            const Index p = col_parent(k);
            env(k) = p < 0 ? ek : math::min(ek, env(p) + col_tan(k) * col_dist(k));
          });
          t.team_barrier();
        }
      });
}

struct SurfaceParams {
  Real tan_repose = 0.6249;    // tan(32 deg)
  Real relax_tan = 0.05;       // excess slope (tan) at which the avalanche runs at full speed
  Real avalanche_speed = 3.0;  // m/s, surface-layer speed scale [est]
  Real layer_m = 0.04;         // m, thickness of the surface layer (~10 particle diameters)
  Real restore = 1.0;          // share of the slope-restoring volume an avalanche may move per step
  Real settle_speed = 1.0;     // m/s
  Real lateral_nz = 0.5;       // |n_z| below this: a side face; above: a floor/ceiling face
};

// Desired surface rates Js(f) [solids m^3/s, owner -> neighbour] on interior faces:
//  - settling on floor faces (not on the channel's own column faces): material above a cell that
//    is not full falls into it at settle_speed;
//  - avalanche on side faces: where the settled free surface e_D of a column exceeds its
//    neighbour's by more than tan(theta_r) d_h, every cell D of its surface layer (the cells
//    reaching within `layer_m` of e_D) spills into the neighbour cell R at its level (R not full)
//    at avalanche_speed over the face (full speed from an excess slope relax_tan on). vmax(f)
//    [solids m^3] is the most an avalanche may move in one step: a share `restore` of the volume
//    that restores the slope between the two columns plus what the receiver passed on in the
//    last step (shared by the layer's cells by height), so the surface does not overshoot below
//    the repose angle whatever dt is; into the channel there is no such cap.
//  - the repose envelope: across the face from a column to its parent column (the neighbour one
//    step nearer the channel, or nearer the axis inside the channel), a column that stands above env (the lowest surface the downstream
//    surface allows, see repose_envelope) also spills every cell above env, up to the material
//    above env. Without it a slope steeper than the repose angle only relaxes by neighbour
//    exchanges, one column per step, so a crater N columns wide needs ~N^2 steps to reach the
//    angle of repose and the discharge time grows with the resolution.
template <class E>
inline void surface_rates(const E& exec, const MeshViewsIn<MemOf<E>>& m, const FlowThresholds th, const SurfaceParams sp,
                          const ConstScalarFieldIn<MemOf<E>>& phi, const ConstScalarFieldIn<MemOf<E>>& e, const ConstScalarFieldIn<MemOf<E>>& z_bot,
                          const ConstScalarFieldIn<MemOf<E>>& z_top, const ConstIndexViewIn<MemOf<E>>& up,
                          const Kokkos::View<const int*, Layout, MemOf<E>>& channel_face,
                          const Kokkos::View<const int*, Layout, MemOf<E>>& channel_cell,
                          const ConstScalarFieldIn<MemOf<E>>& pass_on, Real dt_prev, const ConstIndexViewIn<MemOf<E>>& col_of_cell,
                          const ConstIndexViewIn<MemOf<E>>& col_parent, const ConstScalarFieldIn<MemOf<E>>& env, const ScalarFieldIn<MemOf<E>>& Js,
                          const ScalarFieldIn<MemOf<E>>& vmax) {
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_surface_rates"), Kokkos::RangePolicy<E>(exec, 0, m.n_faces),
      KOKKOS_LAMBDA(const Index f) {
        Js(f) = 0.0;
        vmax(f) = 1e300;
        if (f >= m.n_interior_faces || channel_face(f)) return;
        const Index A = fc(f, 0), B = fc(f, 1);
        const Real nz = m.face_normal(f, 2);
        const Real af = m.face_area(f);
        if (math::fabs(nz) >= sp.lateral_nz) {
          const Index hi = nz < 0 ? A : B, lo = nz < 0 ? B : A;  // normal A->B points down: A is above
          if (phi(hi) > th.phi_min && phi(lo) < th.phi_full) {
            const Real rate = af * sp.settle_speed * phi(hi);
            Js(f) = hi == A ? rate : -rate;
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
        for (int side = 0; side < 2; ++side) {
          const Index D = side == 0 ? A : B, R = side == 0 ? B : A;
          if (phi(D) <= th.phi_min || phi(R) >= th.phi_full) continue;
          const Index cD = col_of_cell(D);
          // Height of column D above its repose envelope, towards its parent column only and
          // only downhill.
          const Real above = (col_parent(cD) == col_of_cell(R) && e(D) > e(R)) ? e(D) - env(cD) : 0.0;
          const bool env_cell = above > 0 && z_top(D) > env(cD);
          // The surface layer: cells within layer_m below the settled free surface e_D (and any
          // material above it) spill, and every cell above the envelope; deeper cells do not.
          if (z_top(D) < e(D) - sp.layer_m && !env_cell) continue;
          const Real drop = e(D) - e(R) - sp.tan_repose * dh;
          if (drop <= 0 && !env_cell) continue;
          const Real hD = z_top(D) - z_bot(D), hR = z_top(R) - z_bot(R);
          const Real aD = m.cell_volume(D) / hD, aR = m.cell_volume(R) / hR;  // column cross-sections
          const Real excess = math::max(drop, above) / dh;
          const Real rate = sp.avalanche_speed * af * phi(D) * math::min(1.0, excess / sp.relax_tan);
          Js(f) = side == 0 ? rate : -rate;
          // The layer's cells share the slope-restoring volume by their height, plus what the
          // receiver passed on in the last step (so a chain of cells carries a steady surface
          // flow at a small excess slope); a cell above the envelope may give its material above
          // it. From the crater into the channel there is no cap: the channel carries the
          // material away; between two channel cells the cap holds (no sloshing).
          if (!channel_cell(R) || channel_cell(D)) {
            Real v = drop > 0 ? sp.restore * th.phi_flow * drop / (1.0 / aD + 1.0 / aR) * math::min(1.0, hD / sp.layer_m)
                              : 0.0;
            if (env_cell) {
              // Material settles at the bottom of a cell: its top is z_bot + min(1, phi/phi_flow) h.
              const Real mtop = z_bot(D) + math::min(1.0, phi(D) / th.phi_flow) * hD;
              const Real v_env = th.phi_flow * aD * math::max(0.0, mtop - math::max(env(cD), z_bot(D)));
              v = math::max(v, sp.restore * v_env);
            }
            vmax(f) = v + pass_on(R) * dt_prev * math::min(1.0, hD / sp.layer_m);
          }
        }
      });
}

// Per-cell budgets of the surface fluxes for a step dt, in four kernels (a decomposed run refreshes
// the ghosts' lambda and mu between them): each avalanche moves at most vmax(f); lambda(c) scales
// what c gives (at most theta of its content, theta/2 in a channel cell), mu(c) what it takes (at
// most its room to phi_flow, half of it in a channel cell); then Js(f) *= lambda(donor) mu(receiver).
template <class E>
inline void surface_slope_cap(const E& exec, const MeshViewsIn<MemOf<E>>& m, Real dt, const ConstScalarFieldIn<MemOf<E>>& vmax,
                              const ScalarFieldIn<MemOf<E>>& Js) {
  Kokkos::parallel_for(
      GF_LABEL("kinematic_surface_slope_cap"), Kokkos::RangePolicy<E>(exec, 0, m.n_interior_faces),
      KOKKOS_LAMBDA(const Index f) {
        const Real cap = vmax(f) / dt;
        if (math::fabs(Js(f)) > cap) Js(f) = Js(f) > 0 ? cap : -cap;
      });
}

template <class E>
inline void surface_give_factor(const E& exec, const MeshViewsIn<MemOf<E>>& m, Real dt, Real theta, const ConstScalarFieldIn<MemOf<E>>& phi,
                                const Kokkos::View<const int*, Layout, MemOf<E>>& channel_cell,
                                const ConstScalarFieldIn<MemOf<E>>& Js, const ScalarFieldIn<MemOf<E>>& lambda) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_surface_lambda"), Kokkos::RangePolicy<E>(exec, 0, m.n_local),
      KOKKOS_LAMBDA(const Index c) {
        Real out = 0;
        for (Index j = off(c); j < off(c + 1); ++j) out += math::max(sg(j) * Js(cf(j)), 0.0);
        const Real lim = (channel_cell(c) ? 0.5 : 1.0) * theta * phi(c) * m.cell_volume(c) / dt;
        lambda(c) = out > lim ? lim / out : 1.0;
      });
}

template <class E>
inline void surface_take_factor(const E& exec, const MeshViewsIn<MemOf<E>>& m, const FlowThresholds th, Real dt,
                                const ConstScalarFieldIn<MemOf<E>>& phi, const Kokkos::View<const int*, Layout, MemOf<E>>& channel_cell,
                                const ConstScalarFieldIn<MemOf<E>>& Js, const ConstScalarFieldIn<MemOf<E>>& lambda, const ScalarFieldIn<MemOf<E>>& mu) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_surface_mu"), Kokkos::RangePolicy<E>(exec, 0, m.n_local),
      KOKKOS_LAMBDA(const Index c) {
        Real in = 0;
        for (Index j = off(c); j < off(c + 1); ++j) {
          const Index f = cf(j);
          const Real v = sg(j) * Js(f);
          if (v < 0) {
            const Index nb = fc(f, 0) == c ? fc(f, 1) : fc(f, 0);
            in -= v * lambda(nb);
          }
        }
        const Real room = (channel_cell(c) ? 0.5 : 1.0) * math::max(th.phi_flow - phi(c), 0.0) * m.cell_volume(c) / dt;
        mu(c) = in > room ? room / in : 1.0;
      });
}

template <class E>
inline void surface_apply_factors(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstScalarFieldIn<MemOf<E>>& lambda,
                                  const ConstScalarFieldIn<MemOf<E>>& mu, const ScalarFieldIn<MemOf<E>>& Js) {
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_surface_apply"), Kokkos::RangePolicy<E>(exec, 0, m.n_interior_faces),
      KOKKOS_LAMBDA(const Index f) {
        const Real u = Js(f);
        if (u == 0.0) return;
        const Index d = u > 0 ? fc(f, 0) : fc(f, 1), r = u > 0 ? fc(f, 1) : fc(f, 0);
        Js(f) = u * lambda(d) * mu(r);
      });
}

// Channel flux, one thread per column (cells listed from the orifice upwards in col_cells,
// col_face(k) = the face below cell k: the outlet face for the bottom cell). From the bottom up:
// j_k = min(q_col, theta V_k phi_k / dt - surface outflow of k,
//           j_{k-1} + surface outflow of k-1 + room of k-1 / dt - surface inflow of k-1),
// so no cell gives more than theta of its content and none overfills. Writes Jc on the column
// faces (solids m^3/s, owner -> neighbour) and the cell's downward rate in jdown.
template <class E>
inline void channel_flux(const E& exec, const MeshViewsIn<MemOf<E>>& m, const FlowThresholds th, Real dt, Real theta,
                         const ConstIndexViewIn<MemOf<E>>& col_off, const ConstIndexViewIn<MemOf<E>>& col_cells, const ConstIndexViewIn<MemOf<E>>& col_face,
                         const ConstScalarFieldIn<MemOf<E>>& col_rate, const ConstScalarFieldIn<MemOf<E>>& phi, const ConstScalarFieldIn<MemOf<E>>& Js,
                         const ScalarFieldIn<MemOf<E>>& Jc, const ScalarFieldIn<MemOf<E>>& jdown) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  auto fc = m.face_cells;
  const Index ncol = static_cast<Index>(col_off.extent(0)) - 1;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_channel_flux"), Kokkos::RangePolicy<E>(exec, 0, ncol), KOKKOS_LAMBDA(const Index k) {
        const Real q = col_rate(k);
        Real jprev = 0, slack = 0;
        for (Index i = col_off(k); i < col_off(k + 1); ++i) {
          const Index c = col_cells(i);
          Real sout = 0, s_in = 0;
          for (Index j = off(c); j < off(c + 1); ++j) {
            const Real v = sg(j) * Js(cf(j));
            if (v > 0) sout += v; else s_in -= v;
          }
          const Real content = phi(c) > th.phi_min ? theta * phi(c) * m.cell_volume(c) / dt - sout : 0.0;
          Real jj = math::min(q, content);
          if (i > col_off(k)) jj = math::min(jj, jprev + slack);
          jj = math::max(jj, 0.0);
          const Index f = col_face(i);
          Jc(f) = fc(f, 0) == c ? jj : -jj;
          jdown(c) = jj;
          jprev = jj;
          slack = sout + math::max(th.phi_flow - phi(c), 0.0) * m.cell_volume(c) / dt - s_in;
          slack = math::max(slack, 0.0);
        }
      });
}

// Transport flux U_T = J / phi_donor (so the solids rate is J with the donor's composition) and
// the packed-bulk rate Ub = J / phi_flow; J = Js + Jc (its channel and surface parts in packed
// bulk are Jc / phi_flow and Js / phi_flow, made on demand). Flow state per cell: 1 channel cell
// passing material on, 2 moved by a surface flux, 0 stagnant or empty.
template <class E>
inline void combine_flux(const E& exec, const MeshViewsIn<MemOf<E>>& m, const FlowThresholds th,
                         const ConstScalarFieldIn<MemOf<E>>& phi, const ConstScalarFieldIn<MemOf<E>>& Js, const ConstScalarFieldIn<MemOf<E>>& Jc,
                         const ConstScalarFieldIn<MemOf<E>>& jdown, const Kokkos::View<const int*, Layout, MemOf<E>>& channel_cell,
                         const ScalarFieldIn<MemOf<E>>& UT, const ScalarFieldIn<MemOf<E>>& Ub,
                         const Kokkos::View<int*, Layout, MemOf<E>>& state, const ScalarFieldIn<MemOf<E>>& pass_on) {
  auto sg = m.cell_face_sign;
  auto fc = m.face_cells;
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_combine_flux"), Kokkos::RangePolicy<E>(exec, 0, m.n_faces),
      KOKKOS_LAMBDA(const Index f) {
        const Real u = Js(f) + Jc(f);
        const Index d = (u >= 0 || fc(f, 1) < 0) ? fc(f, 0) : fc(f, 1);
        const Real pd = phi(d);
        UT(f) = (pd > th.phi_min && u != 0.0) ? u / pd : 0.0;
        Ub(f) = u / th.phi_flow;
      });
  Kokkos::parallel_for(
      GF_LABEL("kinematic_flow_state"), Kokkos::RangePolicy<E>(exec, 0, m.n_local), KOKKOS_LAMBDA(const Index c) {
        Real out = 0;
        for (Index j = off(c); j < off(c + 1); ++j) out += math::max(sg(j) * (Js(cf(j)) + Jc(cf(j))), 0.0);
        pass_on(c) = out;
        int s = 0;
        if (phi(c) > th.phi_min) {
          if (channel_cell(c) && jdown(c) > 0) s = 1;
          else
            for (Index j = off(c); j < off(c + 1); ++j)
              if (Js(cf(j)) != 0.0) s = 2;
        }
        state(c) = s;
      });
}

// Largest |sum_f sign J| / sum_f |J| over full channel cells with a full channel cell above (the
// discrete divergence of the bulk flux in full flowing material).
template <class E>
inline Real max_full_divergence(const E& exec, const MeshViewsIn<MemOf<E>>& m, const FlowThresholds th,
                                const ConstScalarFieldIn<MemOf<E>>& U, const ConstScalarFieldIn<MemOf<E>>& phi,
                                const Kokkos::View<const int*, Layout, MemOf<E>>& channel_cell, const ConstIndexViewIn<MemOf<E>>& up) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  Real r = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("kinematic_divergence"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c, Real& acc) {
        if (!channel_cell(c) || phi(c) < th.phi_full || up(c) < 0 || phi(up(c)) < th.phi_full) return;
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

// Largest desired outflow rate per content, sum_out |J| / (phi_flow V) [1/s] over the channel rate
// and the settling (floor-face) rates, for the bulk CFL. Avalanches are left out: they are capped
// per step by the slope-restoring volume and the donor's budget instead.
template <class E>
inline Real desired_rate_max(const E& exec, const MeshViewsIn<MemOf<E>>& m, const FlowThresholds th, const ConstScalarFieldIn<MemOf<E>>& Js,
                             const ConstScalarFieldIn<MemOf<E>>& cell_rate, Real lateral_nz) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  Real r = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("kinematic_bulk_rate"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c, Real& acc) {
        Real out = cell_rate(c);
        for (Index j = off(c); j < off(c + 1); ++j)
          if (math::fabs(m.face_normal(cf(j), 2)) >= lateral_nz) out += math::max(sg(j) * Js(cf(j)), 0.0);
        const Real x = out / (th.phi_flow * m.cell_volume(c));
        if (x > acc) acc = x;
      },
      Kokkos::Max<Real>(r));
  return r;
}

// Cell velocity from the face fluxes, u_c = (1/V) sum_f sign U_f (x_f - x_c) (exact for a uniform
// field on a closed cell), zero outside flowing cells.
template <class E>
inline void cell_velocity(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstScalarFieldIn<MemOf<E>>& U,
                          const Kokkos::View<const int*, Layout, MemOf<E>>& state, const VecFieldIn<MemOf<E>>& u) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_cell_velocity"), Kokkos::RangePolicy<E>(exec, 0, m.n_local),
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
// then max with the shear rate of the avalanche layer u_s / delta: u_s the fastest surface-flow
// speed |Js| / (phi_flow A_f) over the cell's side faces, delta = layer_m the layer's thickness
// (~10 d). The layer's own shear rate is thus set by its speed and its physical thickness, not by
// the cell size (the one-cell form sum |Js| / (2 phi_flow V) ~ u_s / dx grew under refinement).
template <class E>
inline void shear_rate(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstVecFieldIn<MemOf<E>>& u, const ConstScalarFieldIn<MemOf<E>>& Js,
                       Real phi_flow, Real lateral_nz, Real layer_m, const ScalarFieldIn<MemOf<E>>& gdot) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto sg = m.cell_face_sign;
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_shear_rate"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned), KOKKOS_LAMBDA(const Index c) {
        Real g[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
        Real us = 0;
        for (Index j = off(c); j < off(c + 1); ++j) {
          const Index f = cf(j);
          const Index nb = fc(f, 0) == c ? fc(f, 1) : fc(f, 0);
          Real n[3], uf[3];
          for (int d = 0; d < 3; ++d) n[d] = sg(j) * m.face_normal(f, d);
          if (nb >= 0) {
            for (int d = 0; d < 3; ++d) uf[d] = 0.5 * (u(c, d) + u(nb, d));
            if (math::fabs(n[2]) < lateral_nz) us = math::max(us, math::fabs(Js(f)) / (phi_flow * m.face_area(f)));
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
        gdot(c) = math::max(math::sqrt(2.0 * dd), us / layer_m);
      });
}

// w(f) = A_f / dn on interior faces (0 on boundary faces): the sweep's face weights, made once.
template <class E>
inline void shear_band_weights(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ScalarFieldIn<MemOf<E>>& w) {
  auto fc = m.face_cells;
  const Index nint = m.n_interior_faces;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_shear_band_weights"), Kokkos::RangePolicy<E>(exec, 0, m.n_faces), KOKKOS_LAMBDA(const Index f) {
        w(f) = f < nint ? m.face_area(f) / face_normal_distance(m, f, fc(f, 0), fc(f, 1)) : 0.0;
      });
}

// The shear band of finite width: the cell shear rate of the channel model jumps at the channel
// edge and at the base of the surface layer within one cell, so its peak grows like 1/h (what
// is mesh-independent is its integral across the band, the velocity jump). A real shear band is
// some diameters wide (5-10 d; the cooperativity length of nonlocal rheology, Kamrin & Koval
// 2012, PRL 108 178301, is a few d). One sweep of the heat equation dg/dtau = lap g restricted to
// material cells (no flux across walls or into empty cells):
//   g'(c) = g(c) + alpha sum_f A_f (g(nb) - g(c)) / (dn V_c),
// a convex combination while alpha sum_f A_f / (dn V_c) <= 1 (so g stays >= 0 and its volume
// integral is kept to round-off). N sweeps with N alpha = sigma^2 / 2 are a Gaussian filter of standard
// deviation sigma: the band keeps its integral and gets the physical width whatever the cell size.
template <class E>
inline void shear_band_sweep(const E& exec, const MeshViewsIn<MemOf<E>>& m, const FlowThresholds th, Real alpha,
                             const ConstScalarFieldIn<MemOf<E>>& w, const ConstScalarFieldIn<MemOf<E>>& phi,
                             const ConstScalarFieldIn<MemOf<E>>& g, const ScalarFieldIn<MemOf<E>>& out) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto fc = m.face_cells;
  const Index nint = m.n_interior_faces;
  Kokkos::parallel_for(
      GF_LABEL("kinematic_shear_band_sweep"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned), KOKKOS_LAMBDA(const Index c) {
        const Real gc = g(c);
        if (phi(c) <= th.phi_min) {
          out(c) = gc;
          return;
        }
        Real s = 0;
        for (Index j = off(c); j < off(c + 1); ++j) {
          const Index f = cf(j);
          if (f >= nint) continue;
          const Index nb = fc(f, 0) == c ? fc(f, 1) : fc(f, 0);
          if (phi(nb) <= th.phi_min) continue;
          s += w(f) * (g(nb) - gc);
        }
        out(c) = gc + alpha * s / m.cell_volume(c);
      });
}

// Largest sum_f w(f) / V_c over owned cells: the sweep is convex for alpha <= 1 / this.
template <class E>
inline Real shear_band_stiffness(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstScalarFieldIn<MemOf<E>>& w) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  Real r = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("kinematic_shear_band_stiffness"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c, Real& acc) {
        Real s = 0;
        for (Index j = off(c); j < off(c + 1); ++j) s += w(cf(j));
        s /= m.cell_volume(c);
        if (s > acc) acc = s;
      },
      Kokkos::Max<Real>(r));
  return r;
}

}  // namespace granflow::kernels
