// SPDX-License-Identifier: BSD-3-Clause
// Psychrometrics of the interstitial air: Buck saturation pressure, saturation vapour density,
// mixing ratio, relative humidity and the binary diffusivity of water vapour in air.
// Device-callable; SI units (temperatures in kelvin unless a name says otherwise).
#pragma once

#include "core/types.hpp"

namespace granflow::caking {

constexpr Real kelvin_offset = 273.15;
constexpr Real gas_constant = 8.314462618;     // J/(mol K), CODATA 2018
constexpr Real molar_mass_water = 0.01801528;  // kg/mol
constexpr Real molar_mass_ratio = 0.62198;     // M_w / M_dry-air, as in the mixing-ratio formula

// Buck (1996) saturation vapour pressure over liquid water, in Pa:
//   e_s = 611.21 exp((18.678 - t/234.5) (t/(257.14 + t))),  t in deg C.
// (Buck, A.L., J. Appl. Meteor. 20 (1981) 1527, updated in the 1996 Buck Research manual;
// stated error < 0.05 % between -40 and 50 C.) Used over water also below 0 C: a bag that
// cools below freezing would need the ice branch, which this scene does not model.
KOKKOS_INLINE_FUNCTION Real buck_saturation_pressure(Real temp_k) {
  const Real t = temp_k - kelvin_offset;
  return 611.21 * math::exp((18.678 - t / 234.5) * (t / (257.14 + t)));
}

// Saturation vapour density (kg/m^3) from the ideal-gas law for the vapour.
KOKKOS_INLINE_FUNCTION Real saturation_vapour_density(Real temp_k) {
  return buck_saturation_pressure(temp_k) * molar_mass_water / (gas_constant * temp_k);
}

KOKKOS_INLINE_FUNCTION Real vapour_pressure_from_density(Real rho_v, Real temp_k) {
  return rho_v * gas_constant * temp_k / molar_mass_water;
}

// Mixing ratio x = 0.62198 p_v / (p - p_v), kg vapour per kg dry air.
KOKKOS_INLINE_FUNCTION Real mixing_ratio(Real p_v, Real p_total) { return molar_mass_ratio * p_v / (p_total - p_v); }

// Relative humidity (water activity of the air) from vapour density and temperature.
KOKKOS_INLINE_FUNCTION Real relative_humidity(Real rho_v, Real temp_k) { return rho_v / saturation_vapour_density(temp_k); }

// Binary diffusivity of water vapour in air, D_v = D_ref (T/273.15)^n (p_ref/p). With
// D_ref = 2.178e-5 m^2/s and n = 1.81 at p_ref = 101325 Pa (the correlation documented in src/README.md).
struct VapourDiffusivity {
  Real d_ref = 2.178e-5;
  Real exponent = 1.81;
  Real pressure_ratio = 1.0;  // p_ref / p
  KOKKOS_INLINE_FUNCTION Real operator()(Real temp_k) const {
    return d_ref * math::pow(temp_k / kelvin_offset, exponent) * pressure_ratio;
  }
};

}  // namespace granflow::caking
