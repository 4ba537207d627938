// SPDX-License-Identifier: BSD-3-Clause
// Segregation drift as pairwise, volume-neutral exchange fluxes between size classes
// (src/README.md): percolation along gravity, shear-induced segregation up the shear-rate gradient, and
// diffusion down concentration gradients. Written per interior face so that sum_k G(f,k) = 0
// exactly (hence sum_i c_i u_seg,i = 0 and phi is untouched face by face), upwinded on each
// class's donor so no class can leave a cell it is absent from.
//
// For a face f between owner A and neighbour B (unit normal n from A to B, area A_f) and a pair of
// classes (i, j) with relative normal drift s = (u_i - u_j).n, class i moves A->B and j moves
// B->A at the volume rate  A_f phi_f s c_i(A) c_j(B)  when s > 0, and the mirror with c_i(B) c_j(A)
// when s < 0; phi_f = min(phi_A, phi_B), so nothing is exchanged with an empty cell. The sum over
// j reproduces the continuum flux f_i u_seg,i = phi sum_j c_i c_j w_ij (w antisymmetric).
//
//  percolation:  w_ij = -g_hat C_S min(d_i, d_j) ln(d_i/d_j) gdot          (Fan et al. 2014)
//  shear-induced: w_ij = C_K ln(d_i/d_j) dbar^2 grad(gdot) chi(gdot_min),
//                 chi(x) = x / (x + gdot_c)                                   [est, see segregation.hpp]
//  diffusion:    G_i -= A_f phi_f D_f (c_i(B) - c_i(A)) / dn,  D = C_D gdot dbar^2  (Fan et al. 2015)
// Diffusion summed over all classes is zero because sum_i c_i = 1 on both sides.
#pragma once

#include "kernels/mesh_views.hpp"

namespace granflow::kernels {

constexpr int kMaxDriftClasses = 16;

struct DriftParams {
  bool percolation = true;
  bool shear = true;
  bool diffusion = true;
  Real C_S = 0.26;
  Real C_K = 1.0;
  Real C_D = 0.042;
  Real gdot_c = 0.1;            // 1/s: below it the shear-gradient drift fades out linearly
  Real g_hat[3] = {0, 0, -1};   // unit vector along gravity
  Real phi_min = 1e-9;          // cells emptier than this exchange nothing
  int n_classes = 0;
  Real d[kMaxDriftClasses] = {};  // class diameters [m]
};

// G(f,k) for interior faces; `rate(f)` (optional, may be empty) receives the exchange conductance
// of the face, A_f (max_pairs |s| + D/dn) [m^3/s], for the exchange CFL. The max (not the sum)
// over pairs bounds what class i loses, A_f phi_f c_i sum_j |s_ij| c_j <= A_f phi_f c_i max|s|,
// and does not change when a class is split into equal-size parts.
template <class E>
inline void drift_exchange(const E& exec, const MeshViewsIn<MemOf<E>>& m, const DriftParams p, const ConstCellFieldIn<MemOf<E>>& q,
                           const ConstScalarFieldIn<MemOf<E>>& gdot, const FaceFieldIn<MemOf<E>>& G, const ScalarFieldIn<MemOf<E>>& rate) {
  const Index nk = p.n_classes;
  const bool want_rate = rate.extent(0) > 0;
  auto fc = m.face_cells;
  Kokkos::parallel_for(
      GF_LABEL("drift_exchange"), Kokkos::RangePolicy<E>(exec, 0, m.n_interior_faces),
      KOKKOS_LAMBDA(const Index f) {
        const Index A = fc(f, 0), B = fc(f, 1);
        Real phiA = 0, phiB = 0;
        for (Index k = 0; k < nk; ++k) {
          phiA += q(A, k);
          phiB += q(B, k);
        }
        for (Index k = 0; k < nk; ++k) G(f, k) = 0.0;
        const Real phif = math::min(phiA, phiB);
        if (want_rate) rate(f) = 0.0;
        if (phif <= p.phi_min) return;
        Real cA[kMaxDriftClasses], cB[kMaxDriftClasses];
        Real dbarA = 0, dbarB = 0;
        for (Index k = 0; k < nk; ++k) {
          cA[k] = math::max(q(A, k), 0.0) / phiA;
          cB[k] = math::max(q(B, k), 0.0) / phiB;
          dbarA += cA[k] * p.d[k];
          dbarB += cB[k] * p.d[k];
        }
        const Real af = m.face_area(f);
        const Real dn = face_normal_distance(m, f, A, B);
        const Real gA = gdot(A), gB = gdot(B);
        const Real gf = 0.5 * (gA + gB);
        const Real gmin = math::min(gA, gB);
        const Real dbar = 0.5 * (dbarA + dbarB);
        Real gn = 0;  // -g_hat . n: the "up" component of the face normal
        for (int d = 0; d < 3; ++d) gn -= p.g_hat[d] * m.face_normal(f, d);
        const Real chi = gmin > 0 ? gmin / (gmin + p.gdot_c) : 0.0;
        const Real grad_n = (gB - gA) / dn;
        Real max_abs = 0;
        if (p.percolation || p.shear) {
          for (Index i = 0; i < nk; ++i)
            for (Index j = i + 1; j < nk; ++j) {
              const Real lr = math::log(p.d[i] / p.d[j]);
              if (lr == 0.0) continue;
              Real s = 0;
              if (p.percolation) s += p.C_S * math::min(p.d[i], p.d[j]) * lr * gf * gn;
              if (p.shear) s += p.C_K * lr * dbar * dbar * grad_n * chi;
              const Real ex = s > 0 ? af * phif * s * cA[i] * cB[j] : af * phif * s * cB[i] * cA[j];
              G(f, i) += ex;
              G(f, j) -= ex;
              max_abs = math::max(max_abs, math::fabs(s));
            }
        }
        Real dterm = 0;
        if (p.diffusion && gf > 0) {
          const Real D = p.C_D * gf * dbar * dbar;
          dterm = D / dn;
          for (Index k = 0; k < nk; ++k) G(f, k) -= af * phif * dterm * (cB[k] - cA[k]);
        }
        if (want_rate) rate(f) = af * (max_abs + dterm);
      });
}

// Largest sum over a cell's faces of rate(f) / V [1/s]: dt <= cfl / this keeps every class
// non-negative under the exchange alone (each class leaves at most c_i phi_f <= f_i per face).
template <class E>
inline Real drift_rate_max(const E& exec, const MeshViewsIn<MemOf<E>>& m, const ConstScalarFieldIn<MemOf<E>>& rate) {
  auto off = m.cell_face_offsets;
  auto cf = m.cell_faces;
  auto vol = m.cell_volume;
  const Index nint = m.n_interior_faces;
  Real r = 0;
  Kokkos::parallel_reduce(
      GF_LABEL("drift_rate_max"), Kokkos::RangePolicy<E>(exec, 0, m.n_owned),
      KOKKOS_LAMBDA(const Index c, Real& acc) {
        Real s = 0;
        for (Index j = off(c); j < off(c + 1); ++j)
          if (cf(j) < nint) s += rate(cf(j));
        const Real x = s / vol(c);
        if (x > acc) acc = x;
      },
      Kokkos::Max<Real>(r));
  return r;
}

}  // namespace granflow::kernels
