// SPDX-License-Identifier: BSD-3-Clause
// Psychrometrics, GAB isotherm and bridge/Rumpf relations against reference values.
#include <gtest/gtest.h>

#include <cmath>

#include "models/caking/bridges.hpp"
#include "models/caking/isotherm.hpp"
#include "models/caking/psychrometrics.hpp"

using namespace granflow;
using namespace granflow::caking;

namespace {
Real celsius(Real t) { return t + kelvin_offset; }
}  // namespace

// Reference: saturation pressure of water from the IAPWS-95 formulation (Wagner & Pruss,
// J. Phys. Chem. Ref. Data 31 (2002) 387; the usual steam-table values): 611.657 Pa at the triple
// point 0.01 C, 2339.2 Pa at 20 C, 7384.9 Pa at 40 C, 19946 Pa at 60 C. Buck (1996) states
// < 0.05 % error from -40 to 50 C; we allow 0.1 % (0.2 % at 60 C, outside Buck's fitted range).
TEST(Psychrometrics, BuckSaturationPressureMatchesIapws) {
  struct P {
    Real t_c, p_pa, rel_tol;
  };
  const P pts[] = {{0.01, 611.657, 1e-3}, {20.0, 2339.2, 1e-3}, {40.0, 7384.9, 1e-3}, {60.0, 19946.0, 2e-3}};
  for (const P& p : pts) {
    const Real got = buck_saturation_pressure(celsius(p.t_c));
    EXPECT_NEAR(got, p.p_pa, p.rel_tol * p.p_pa) << "at " << p.t_c << " C";
  }
  // Monotone and strictly increasing (a sign error in the exponent would fail this).
  EXPECT_LT(buck_saturation_pressure(celsius(10)), buck_saturation_pressure(celsius(11)));
}

// Reference: saturation humidity ratio at 101.325 kPa from the ASHRAE Handbook of Fundamentals
// (2017, ch. 1, table 2): 0.007659 at 10 C, 0.014758 at 20 C, 0.027329 at 30 C. ASHRAE includes
// the enhancement factor f ~ 1.004 for moist air, which the ideal-mixture formula here omits, so
// the expected deviation is ~0.4-0.5 %; the tolerance is 1 %.
TEST(Psychrometrics, SaturationMixingRatioMatchesAshrae) {
  struct P {
    Real t_c, w;
  };
  const P pts[] = {{10.0, 0.007659}, {20.0, 0.014758}, {30.0, 0.027329}};
  for (const P& p : pts) {
    const Real got = mixing_ratio(buck_saturation_pressure(celsius(p.t_c)), 101325.0);
    EXPECT_NEAR(got, p.w, 0.01 * p.w) << "at " << p.t_c << " C";
    EXPECT_LT(got, p.w) << "without the enhancement factor the ideal value lies below ASHRAE's";
  }
}

TEST(Psychrometrics, VapourDensityAndDiffusivity) {
  // Ideal-gas vapour density at 20 C: 2339.2 Pa * 0.018015 / (8.31446 * 293.15) = 0.017290 kg/m^3
  // (steam tables give a saturated-vapour density of 0.01731 kg/m^3 at 20 C).
  EXPECT_NEAR(saturation_vapour_density(celsius(20)), 0.01731, 0.002 * 0.01731);
  const Real rs = saturation_vapour_density(celsius(25));
  EXPECT_NEAR(relative_humidity(0.5 * rs, celsius(25)), 0.5, 1e-14);
  EXPECT_NEAR(vapour_pressure_from_density(rs, celsius(25)), buck_saturation_pressure(celsius(25)), 1e-9);
  VapourDiffusivity d;
  EXPECT_DOUBLE_EQ(d(273.15), 2.178e-5);
  EXPECT_NEAR(d(293.15), 2.178e-5 * std::pow(293.15 / 273.15, 1.81), 1e-18);  // = 2.476e-5
  EXPECT_NEAR(d(293.15), 2.476e-5, 0.002e-5);
}

// GAB values computed by hand from X = Xm C K a / ((1 - K a)(1 - K a + C K a)) with Xm = 2e-4,
// C = 5, K = 0.95 (e.g. a = 0.4: K a = 0.38, X = 3.8e-4 / (0.62 * 2.52) = 2.4321557e-4), the BET
// limit K = 1 (a = 0.1: 1e-4 / (0.9 * 1.4) = 7.9365079e-5), and the Arrhenius factors at 10 C.
TEST(Isotherm, GabMatchesHandValues) {
  GabIsotherm g;
  g.monolayer = 2e-4;
  g.c_ref = 5.0;
  g.k_ref = 0.95;
  g.c_enthalpy = 0;
  g.k_enthalpy = 0;
  const Real T = 293.15;
  EXPECT_NEAR(g.x_eq(0.2, T), 1.3327721661e-4, 1e-13);
  EXPECT_NEAR(g.x_eq(0.4, T), 2.4321556580e-4, 1e-13);
  EXPECT_NEAR(g.x_eq(0.6, T), 4.0414066931e-4, 1e-13);
  EXPECT_NEAR(g.x_eq(0.85, T), 9.9167971508e-4, 1e-13);
  EXPECT_EQ(g.x_eq(0.0, T), 0.0);
  GabIsotherm bet = g;
  bet.k_ref = 1.0;
  EXPECT_NEAR(bet.x_eq(0.1, T), 7.9365079365e-5, 1e-14);
  EXPECT_NEAR(bet.x_eq(0.3, T), 1.9480519481e-4, 1e-14);
  // Temperature dependence: C(10 C) = 5 exp(5000/R (1/283.15 - 1/293.15)) = 5.3756871,
  // K(10 C) = 0.95 exp(500/R (...)) = 0.9569076, X(0.6) = 4.1269982e-4.
  GabIsotherm gt = g;
  gt.c_enthalpy = 5000;
  gt.k_enthalpy = 500;
  EXPECT_NEAR(gt.c_of(283.15), 5.375687137, 1e-8);
  EXPECT_NEAR(gt.k_of(283.15), 0.956907599, 1e-8);
  EXPECT_NEAR(gt.x_eq(0.6, 283.15), 4.126998197e-4, 1e-12);
  EXPECT_GT(gt.x_eq(0.6, 283.15), gt.x_eq(0.6, 313.15)) << "positive enthalpies: less uptake when warmer";
}

TEST(Isotherm, DerivativeAndInverse) {
  GabIsotherm g;
  g.c_enthalpy = 5000;
  g.k_enthalpy = 500;
  for (Real a : {0.05, 0.3, 0.6, 0.8, 0.95}) {
    const Real h = 1e-6;
    const Real fd = (g.x_eq(a + h, 300.0) - g.x_eq(a - h, 300.0)) / (2 * h);
    EXPECT_NEAR(g.dx_da(a, 300.0), fd, 1e-7 * std::fabs(fd)) << "a = " << a;
    const Real x = g.x_eq(a, 300.0);
    EXPECT_NEAR(gab_inverse(g, x, 300.0, 0.99), a, 1e-12);
  }
  EXPECT_LT(gab_inverse(g, 1.0, 300.0, 0.85), 0.0) << "moisture above X_eq(a_max) is reported";
}

// Bridge geometry and Rumpf strength by hand: d = 0.5 mm, rho_s = 1588, eps = 0.44, s = 1e-4:
// m_p = 1588 pi d^3/6 = 1.03934e-7 kg, n_c = pi/0.44 = 7.13999, V_b = 2 s m_p/(rho_s n_c)
// = 1.83333e-15 m^3, b = (d V_b/pi)^(1/4) = 2.32416e-5 m, F = 1e6 pi b^2 = 1.69700e-3 N,
// sigma = 9/8 (0.56/0.44) F / d^2 = 9719.2 Pa.
TEST(Bridges, NeckRadiusAndRumpfStrength) {
  BridgeModel b;
  b.particle_diameter = 5e-4;
  b.solid_density = 1588;
  b.bridge_strength = 1e6;
  b.coordination_voidage = 3.14159265358979;
  const Real v = b.bridge_volume(1e-4, 0.44);
  EXPECT_NEAR(v, 1.833333e-15, 1e-5 * 1.833333e-15);
  const Real r = b.neck_radius(1e-4, 0.44);
  EXPECT_NEAR(r, std::pow(5e-4 * v / M_PI, 0.25), 1e-18);
  EXPECT_NEAR(r, 2.32416e-5, 1e-5 * 2.32416e-5);
  EXPECT_NEAR(b.rumpf_strength(r, 0.44), 9719.2, 0.5);
  // Check the filled-gap volume formula pi b^4/(2R) by quadrature of the exact sphere gap.
  const Real R = 2.5e-4, bb = 3e-5;
  Real vq = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Real rr = (i + 0.5) * bb / n;
    vq += 2 * M_PI * rr * 2 * (R - std::sqrt(R * R - rr * rr)) * bb / n;
  }
  EXPECT_NEAR(M_PI * std::pow(bb, 4) / (2 * R), vq, 0.01 * vq) << "small-neck approximation within 1 % at b/R = 0.12";
  EXPECT_EQ(b.neck_radius(0.0, 0.44), 0.0);
  EXPECT_EQ(b.deposited(-1e-3), 0.0) << "no bridge mass where moisture is gained";
  EXPECT_NEAR(b.deposited(1e-4), b.contact_fraction * b.solubility * 1e-4, 1e-20);
}
