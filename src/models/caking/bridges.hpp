// SPDX-License-Identifier: BSD-3-Clause
// Solid bridges between particles and the Rumpf tensile strength of the cake.
//
// Bridge model (Christakis et al. 2006 model family; see src/README.md):
// - The moisture held by the crystals (adsorbed film plus condensed bridge liquid) is a
//   saturated solution of the solid. When that moisture leaves the solids (evaporation), the
//   solute it held crystallises; the fraction `contact_fraction` of it sits at particle contacts
//   and becomes solid-bridge mass. Deposited bridge mass is never redissolved (irreversible
//   hardening: repeated day/night cycles accumulate strength, as the paper describes).
// - Per contact, with n_c = (k eps)/eps contacts per particle (Rumpf: k eps ~ pi) and each
//   contact shared by two particles, the bridge volume is V_b = 2 s m_p / (rho_s n_c), where s is
//   the bridge mass per kg of solids and m_p = rho_s pi d^3/6.
// - Neck radius b: the bridge fills the gap between two touching spheres of radius R = d/2 out to
//   radius b. The gap height at distance r from the axis is r^2/R for r << R, so
//   V_b = int_0^b 2 pi r (r^2/R) dr = pi b^4 / (2R)  =>  b = (2 R V_b / pi)^(1/4).
// - Bridge force F = sigma_b pi b^2 (tensile strength of the crystallised bridge material).
// - Rumpf (1958): sigma_t = C_R ((1 - eps)/eps) F / d^2, C_R = 9/8 for k eps = pi.
#pragma once

#include "core/constants.hpp"
#include "core/types.hpp"

namespace granflow::caking {

struct BridgeModel {
  Real particle_diameter = 5e-4;    // m (Sauter mean when a size distribution is given)
  Real solid_density = 1588;        // kg/m^3
  Real solubility = 2.0;            // kg solute / kg water in the saturated solution
  Real contact_fraction = 0.2;      // share of the crystallising solute that ends up at contacts
  Real bridge_strength = 1e6;       // Pa, tensile strength of the bridge material
  Real rumpf_coefficient = 9.0 / 8.0;
  Real coordination_voidage = kPi;  // k eps ~ pi (Rumpf)

  // Bridge volume per contact (m^3) for bridge mass s (kg per kg solids) at voidage eps.
  KOKKOS_INLINE_FUNCTION Real bridge_volume(Real s, Real eps) const {
    const Real d = particle_diameter;
    const Real m_p = solid_density * kPi * d * d * d / 6.0;
    const Real n_c = coordination_voidage / eps;
    return 2.0 * s * m_p / (solid_density * n_c);
  }
  KOKKOS_INLINE_FUNCTION Real neck_radius(Real s, Real eps) const {
    const Real v = bridge_volume(s, eps);
    if (!(v > 0)) return 0.0;
    return math::pow(particle_diameter * v / kPi, 0.25);  // 2 R = d
  }
  // Rumpf tensile strength (Pa) from the neck radius b.
  KOKKOS_INLINE_FUNCTION Real rumpf_strength(Real b, Real eps) const {
    const Real d = particle_diameter;
    const Real force = bridge_strength * kPi * b * b;
    return rumpf_coefficient * (1.0 - eps) / eps * force / (d * d);
  }
  // Bridge mass (kg/kg solids) deposited when the solids' moisture falls by `loss` kg/kg.
  KOKKOS_INLINE_FUNCTION Real deposited(Real loss) const { return loss > 0 ? contact_fraction * solubility * loss : 0.0; }
};

}  // namespace granflow::caking
