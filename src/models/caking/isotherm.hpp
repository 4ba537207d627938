// SPDX-License-Identifier: BSD-3-Clause
// Equilibrium sorption isotherm X_eq(a_w, T) in the GAB form (Guggenheim-Anderson-de Boer;
// van den Berg 1985), with Arrhenius temperature dependence of C and K:
//   X = X_m C K a / ((1 - K a)(1 - K a + C K a)),
//   C(T) = C_ref exp(H_C/R (1/T - 1/T_ref)),  K(T) = K_ref exp(H_K/R (1/T - 1/T_ref)).
// Device-callable evaluation and derivative; a host inverse a_w(X, T) for initial states.
#pragma once

#include "core/types.hpp"
#include "models/caking/psychrometrics.hpp"

namespace granflow::caking {

struct GabIsotherm {
  Real monolayer = 2e-4;      // X_m, kg water / kg solid
  Real c_ref = 5.0;           // C at t_ref
  Real c_enthalpy = 0.0;      // H_C, J/mol (positive: C falls with temperature)
  Real k_ref = 0.95;          // K at t_ref (K a_w < 1 is required for a_w up to 1)
  Real k_enthalpy = 0.0;      // H_K, J/mol
  Real t_ref = 293.15;        // K

  KOKKOS_INLINE_FUNCTION Real c_of(Real temp_k) const {
    return c_ref * math::exp(c_enthalpy / gas_constant * (1.0 / temp_k - 1.0 / t_ref));
  }
  KOKKOS_INLINE_FUNCTION Real k_of(Real temp_k) const {
    return k_ref * math::exp(k_enthalpy / gas_constant * (1.0 / temp_k - 1.0 / t_ref));
  }
  // Equilibrium moisture (kg/kg) at water activity a (0 <= a, K a < 1).
  KOKKOS_INLINE_FUNCTION Real x_eq(Real a, Real temp_k) const {
    const Real c = c_of(temp_k), k = k_of(temp_k);
    const Real ka = k * a;
    return monolayer * c * ka / ((1.0 - ka) * (1.0 - ka + c * ka));
  }
  // dX_eq/da at fixed temperature (positive for K a < 1, C > 0).
  KOKKOS_INLINE_FUNCTION Real dx_da(Real a, Real temp_k) const {
    const Real c = c_of(temp_k), k = k_of(temp_k);
    const Real ka = k * a;
    const Real u = 1.0 - ka;
    const Real v = 1.0 - ka + c * ka;
    // d/da [ka / (u v)] = k [u v + ka (u (c - 1) ... )] / (u v)^2, written out:
    // d(u v)/da = -k v + u k (c - 1)
    const Real duv = -k * v + u * k * (c - 1.0);
    return monolayer * c * (k * u * v - ka * duv) / ((u * v) * (u * v));
  }
};

// Water activity at which the isotherm gives moisture x (bisection on [0, a_max]); returns a
// negative number if x lies above X_eq(a_max). Host only (initial conditions).
inline Real gab_inverse(const GabIsotherm& g, Real x, Real temp_k, Real a_max) {
  if (x <= 0) return 0.0;
  if (g.x_eq(a_max, temp_k) < x) return -1.0;
  Real lo = 0.0, hi = a_max;
  for (int it = 0; it < 200; ++it) {
    const Real mid = 0.5 * (lo + hi);
    (g.x_eq(mid, temp_k) < x ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace granflow::caking
