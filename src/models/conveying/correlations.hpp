// SPDX-License-Identifier: BSD-3-Clause
// Device-callable correlations for dilute-phase pneumatic conveying: air properties, pipe friction
// factors, particle drag and the Rizk saltation velocity. SI units throughout unless a name says.
#pragma once

#include <Kokkos_Core.hpp>

#include "core/constants.hpp"
#include "core/types.hpp"

namespace granflow::conveying {

// Laminar/turbulent switch of the pipe friction factor (Re_crit ~ 2300, e.g. White, Fluid
// Mechanics, §6.1).
constexpr double kReynoldsCritical = 2300.0;

// Dynamic viscosity of air by Sutherland's law, mu0 = 1.716e-5 Pa s at T0 = 273.15 K, S = 110.4 K
// (White, Viscous Fluid Flow, 3rd ed., Table 1-2).
KOKKOS_INLINE_FUNCTION double air_viscosity_sutherland(double temperature) {
  constexpr double mu0 = 1.716e-5, t0 = 273.15, s = 110.4;
  return mu0 * math::pow(temperature / t0, 1.5) * (t0 + s) / (temperature + s);
}

// Darcy friction factor, smooth pipe: 64/Re below Re_crit, Blasius (1913) f = 0.3164 Re^-1/4 above
// (fitted for 4e3 < Re < 1e5; used unchanged in the transition band).
KOKKOS_INLINE_FUNCTION double friction_factor_blasius(double re) {
  if (re < kReynoldsCritical) return 64.0 / re;
  return 0.3164 * math::pow(re, -0.25);
}

// Darcy friction factor from the Colebrook (1939) equation
//   1/sqrt(f) = -2 log10( (eps/D)/3.7 + 2.51/(Re sqrt(f)) ),
// solved by fixed-point iteration on 1/sqrt(f) (a contraction for turbulent Re) to 1e-15
// relative; 64/Re below Re_crit.
KOKKOS_INLINE_FUNCTION double friction_factor_colebrook(double re, double rel_roughness) {
  if (re < kReynoldsCritical) return 64.0 / re;
  const double inv_ln10 = 1.0 / math::log(10.0);
  double x = 8.0;  // 1/sqrt(f) for f ~ 0.016
  for (int it = 0; it < 100; ++it) {
    const double xn = -2.0 * inv_ln10 * math::log(rel_roughness / 3.7 + 2.51 * x / re);
    const double dx = math::fabs(xn - x);
    x = xn;
    if (dx <= 1e-15 * math::fabs(x)) break;
  }
  return 1.0 / (x * x);
}

// Schiller & Naumann (1933) drag coefficient of a sphere, C_D = 24/Re (1 + 0.15 Re^0.687), with the
// Newton-regime value 0.44 above Re ~ 1000. The switch is taken where the two meet
// (C_D = max(SN, 0.44), Re ~ 985) rather than at exactly 1000, where the usual statement jumps
// from 0.438 to 0.44: a continuous C_D keeps the ODE integration convergent (tests).
KOKKOS_INLINE_FUNCTION double drag_coefficient_schiller_naumann(double re_p) {
  if (re_p <= 0.0) return 0.0;  // only ever multiplied by |u - v| (u - v) = 0
  if (re_p >= 1000.0) return 0.44;
  return math::max(24.0 / re_p * (1.0 + 0.15 * math::pow(re_p, 0.687)), 0.44);
}

// Drag acceleration of one particle (m/s^2), 3/4 (rho_g/rho_p) (C_D/d) |u - v| (u - v).
KOKKOS_INLINE_FUNCTION double drag_acceleration(double rho_g, double mu_g, double rho_p, double d, double u,
                                                double v) {
  const double rel = u - v;
  const double re_p = rho_g * math::fabs(rel) * d / mu_g;
  const double cd = drag_coefficient_schiller_naumann(re_p);
  return 0.75 * (rho_g / rho_p) * (cd / d) * math::fabs(rel) * rel;
}

// Saltation (minimum conveying) air velocity by Rizk (1973), as given in Klinzing et al.,
// Pneumatic Conveying of Solids (2nd ed., 1997):  mu = 10^-delta Fr^chi,  Fr = u_salt/sqrt(g D),
// delta = 1.44 d + 1.96, chi = 1.1 d + 2.5, d in millimetres; mu = solids/air mass-flow ratio.
// Returns 0 for zero loading.
KOKKOS_INLINE_FUNCTION double rizk_saltation_velocity(double loading, double d_mm, double pipe_diameter, double g) {
  if (!(loading > 0.0)) return 0.0;
  const double delta = 1.44 * d_mm + 1.96;
  const double chi = 1.1 * d_mm + 2.5;
  const double fr = math::pow(loading * math::pow(10.0, delta), 1.0 / chi);
  return fr * math::sqrt(g * pipe_diameter);
}

}  // namespace granflow::conveying
