// SPDX-License-Identifier: BSD-3-Clause
// Steady Eulerian line model of a dilute-phase pneumatic conveyor (Christakis et al. §2.2; src/README.md): a chain
// of straights and bends marched from inlet to outlet, per size class. Bends: impact at the outer
// wall, breakage by the class's impact velocity, restitution and sliding deceleration. Straights:
// per-class re-acceleration by drag (RK4 in x), wall friction, gravity, and the gas pressure from
// the momentum balance (Darcy-Weisbach + solids friction/lift + acceleration). Everything here is
// device-callable so a design sweep marches one scenario per thread.
#pragma once

#include <Kokkos_Core.hpp>

#include "core/constants.hpp"
#include "core/types.hpp"
#include "kernels/population_balance.hpp"
#include "models/breakage/breakage_operator.hpp"
#include "models/conveying/correlations.hpp"

namespace granflow::conveying {

constexpr int kMaxClasses = 8;  // fixed-size per-thread arrays

enum ElementKind : int { kStraight = 0, kBend = 1 };

// Why a march stopped (0 = it reached the outlet).
enum MarchStatus : int {
  kMarchOk = 0,
  kImpactBelowTable = 1,
  kImpactAboveTable = 2,
  kImpactNegative = 3,
  kStalled = 4,        // a class lost all forward velocity (blocked pipe)
  kPressureLost = 5,   // absolute pressure fell to zero
  kNotFinite = 6,
  kChoked = 7,         // isothermal air reached its limiting (choking) velocity sqrt(R T)
};

// Geometry columns of LineModel::geom.
enum GeomColumn : int {
  kLength = 0,        // straight length, m
  kSinIncl = 1,       // sin of the inclination (positive upward)
  kCosIncl = 2,
  kBendAngle = 3,     // bend angle, rad
  kBendRadius = 4,    // bend centre-line radius, m
  kSinImpact = 5,     // sin of the impact angle at the outer wall
  kCosImpact = 6,
  kLossCoefficient = 7,  // air minor-loss coefficient of the bend, -
  kGeomColumns = 8
};

struct GasModel {
  int colebrook = 0;           // 0: Blasius, 1: Colebrook
  int isothermal = 0;          // 0: incompressible (inlet density), 1: isothermal ideal gas
  double temperature = 293.15;      // K
  double inlet_pressure = 101325.0;  // Pa, absolute
  double gas_constant = 287.05;      // J/(kg K)
  double viscosity = 1.8e-5;         // Pa s
  double roughness = 0.0;            // m (Colebrook only)
};

// An isothermal gas with friction cannot pass u^2 = R T (the factor 1 - rho u^2/p of the momentum
// equation vanishes and dp/ds diverges); beyond it the march would follow an unphysical branch with
// pressure rising downstream. The march stops when u^2 reaches this share of R T.
constexpr double kChokeShare = 0.99;

KOKKOS_INLINE_FUNCTION bool isothermal_choked(const GasModel& g, double u) {
  return g.isothermal && u * u >= kChokeShare * g.gas_constant * g.temperature;
}

// Defaults are placeholders only; every case sets these (see cases/paper_conveyor.yaml, [est]).
struct SolidsModel {
  double density = 1500.0;         // particle density, kg/m^3
  double inlet_velocity = 1.0;     // m/s, all classes
  double wall_friction = 0.5;      // sliding friction coefficient in bends and strands, -
  double restitution = 0.5;        // normal coefficient of restitution at the bend impact, -
  double friction_factor = 0.003;  // dispersed solids-wall friction factor lambda_p, -
  double strand_length = 0.0;      // m, e-folding length of the strand after a bend; 0: none
  double strand_drag_factor = 1.0; // drag multiplier inside the strand, (0, 1]
};

struct Scenario {
  double air_flow = 0;     // volumetric air flow at the inlet, m^3/s
  double solids_flow = 0;  // kg/s
  double diameter = 0;     // pipe bore, m
};

template <class M>
struct LineModel {
  int n_classes = 0;
  int n_elements = 0;
  Kokkos::View<const int*, M> kind;       // (elements) ElementKind
  Kokkos::View<const int*, M> steps;      // (elements) RK4 steps of a straight
  Kokkos::View<const double**, M> geom;   // (elements, kGeomColumns)
  Kokkos::View<const double*, M> diameter;        // (classes) representative particle diameter, m
  Kokkos::View<const double*, M> inlet_fraction;  // (classes) inlet mass fraction
  breakage::BreakageOperatorViews<M> breakage;
  GasModel gas;
  SolidsModel solids;
  double g = kStandardGravity;
};

// Local gas state from the pressure: density, velocity, viscosity, Darcy factor.
struct GasState {
  double rho, u, mu, f;
};

// Everything a straight's right-hand side needs, as plain numbers (host tests call it too).
struct StraightParams {
  int n = 0;
  double d[kMaxClasses];
  double mdot[kMaxClasses];  // solids mass flow by class, kg/s
  double area, pipe_d, sin_b, cos_b, g;
  double air_mass_flow, rho_inlet, u_inlet;
  double p_start;  // pressure at the start of the current straight, Pa
  double f;        // Darcy factor: Re = mdot_air D/(A mu) is the same everywhere (isothermal too)
  GasModel gas;
  SolidsModel solids;
  int strand;  // 1 when the straight follows a bend
};

KOKKOS_INLINE_FUNCTION GasState gas_state(const StraightParams& sp, double p) {
  GasState s;
  s.mu = sp.gas.viscosity;
  if (sp.gas.isothermal) {
    s.rho = p / (sp.gas.gas_constant * sp.gas.temperature);
    s.u = sp.air_mass_flow / (s.rho * sp.area);
  } else {
    s.rho = sp.rho_inlet;
    s.u = sp.u_inlet;
  }
  s.f = sp.f;
  return s;
}

// Darcy factor of the line: the Reynolds number rho u D/mu = mdot_air D/(A mu) does not change
// along the pipe (constant temperature, so constant viscosity), so it is evaluated once.
KOKKOS_INLINE_FUNCTION double line_friction_factor(const StraightParams& sp) {
  const double re = sp.air_mass_flow * sp.pipe_d / (sp.area * sp.gas.viscosity);
  return sp.gas.colebrook ? friction_factor_colebrook(re, sp.gas.roughness / sp.pipe_d) : friction_factor_blasius(re);
}

// Strand weight after a bend: 1 at the bend exit, decaying as exp(-s/L) (0 when there is none).
KOKKOS_INLINE_FUNCTION double strand_weight(const StraightParams& sp, double s) {
  if (!sp.strand || !(sp.solids.strand_length > 0.0)) return 0.0;
  return math::exp(-s / sp.solids.strand_length);
}

// Particle acceleration (m/s^2, along the pipe) of class i at velocity v.
KOKKOS_INLINE_FUNCTION double particle_acceleration(const StraightParams& sp, const GasState& gs, int i, double v,
                                                    double w, double* wall_and_lift) {
  const double kd = 1.0 - (1.0 - sp.solids.strand_drag_factor) * w;
  const double a_drag = kd * drag_acceleration(gs.rho, gs.mu, sp.solids.density, sp.d[i], gs.u, v);
  const double a_wall =
      (1.0 - w) * sp.solids.friction_factor * v * v / (2.0 * sp.pipe_d) + w * sp.solids.wall_friction * sp.g * math::fabs(sp.cos_b);
  const double a_lift = sp.g * sp.sin_b;
  *wall_and_lift = a_wall + a_lift;
  return a_drag - a_wall - a_lift;
}

// d/ds of the state y = (v_0^2..v_{n-1}^2, dp) along a straight, s from its start, dp the pressure
// lost since the start (p = p_start - dp: small numbers, so the sum keeps its digits).
// Integrating v^2 rather than v removes the 1/v of v dv/ds = a near the slow bend exit and inlet.
// Gas momentum per unit length, with the solids' holdup mdot_i/(A v_i):
//   -dp/ds (1 - rho u^2/p [isothermal]) = f rho u^2/(2D) + rho g sin(b) + sum_i mdot_i a_drag,i/(A v_i)
// i.e. Darcy-Weisbach for the air plus the drag the air spends on the solids, which equals their
// acceleration loss mdot dv/ds plus their wall friction and lift (the Barth additional-loss term,
// lambda_z = lambda_p v/u). The acceleration loss sum_i mdot_i dv_i/A is exact from the step's
// velocities, so the march adds it after each step and this right-hand side carries only the
// rest. A class at rest (v = 0) has no finite holdup and adds nothing; the march stops with
// kStalled if it carries mass.
KOKKOS_INLINE_FUNCTION void straight_rhs(const StraightParams& sp, double s, const double* y, double* dy) {
  const int n = sp.n;
  const double p = sp.p_start - y[n];
  const GasState gs = gas_state(sp, p);
  const double w = strand_weight(sp, s);
  double dp = gs.f * gs.rho * gs.u * gs.u / (2.0 * sp.pipe_d) + gs.rho * sp.g * sp.sin_b;
  for (int i = 0; i < n; ++i) {
    const double v = y[i] > 0.0 ? math::sqrt(y[i]) : 0.0;
    if (sp.mdot[i] == 0.0 && !(v > 0.0)) {
      // A class without mass is only a test particle; once it has stopped it stays stopped.
      dy[i] = 0.0;
      continue;
    }
    double wl = 0.0;
    const double a = particle_acceleration(sp, gs, i, v, w, &wl);
    dy[i] = 2.0 * a;
    if (sp.mdot[i] > 0.0 && v > 0.0) dp += sp.mdot[i] * wl / (sp.area * v);
  }
  if (sp.gas.isothermal) dp /= (1.0 - gs.rho * gs.u * gs.u / p);
  dy[n] = dp;
}

// Velocity at which a dispersed particle of class i stops accelerating (drag = friction + lift),
// by bisection on (0, u); 0 when the air cannot carry it.
KOKKOS_INLINE_FUNCTION double equilibrium_velocity(const StraightParams& sp, const GasState& gs, int i) {
  double lo = 0.0, hi = gs.u, wl = 0.0;
  if (!(particle_acceleration(sp, gs, i, 1e-12 * gs.u, 0.0, &wl) > 0.0)) return 0.0;
  for (int it = 0; it < 200 && hi - lo > 1e-14 * gs.u; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (particle_acceleration(sp, gs, i, mid, 0.0, &wl) > 0.0)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

// One classical RK4 step of size h from s.
KOKKOS_INLINE_FUNCTION void rk4_step(const StraightParams& sp, double s, double h, double* y) {
  const int m = sp.n + 1;
  double k1[kMaxClasses + 1], k2[kMaxClasses + 1], k3[kMaxClasses + 1], k4[kMaxClasses + 1], t[kMaxClasses + 1];
  straight_rhs(sp, s, y, k1);
  for (int i = 0; i < m; ++i) t[i] = y[i] + 0.5 * h * k1[i];
  straight_rhs(sp, s + 0.5 * h, t, k2);
  for (int i = 0; i < m; ++i) t[i] = y[i] + 0.5 * h * k2[i];
  straight_rhs(sp, s + 0.5 * h, t, k3);
  for (int i = 0; i < m; ++i) t[i] = y[i] + h * k3[i];
  straight_rhs(sp, s + h, t, k4);
  for (int i = 0; i < m; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

struct MarchResult {
  double m_out[kMaxClasses];
  double v_out[kMaxClasses];
  double mass_in, mass_out;
  double p_out, pressure_drop;
  double dust_fraction;
  double saltation_velocity;  // at the straight with the smallest margin, m/s
  double saltation_margin;    // min over straights of u/u_salt - 1
  double max_slip_ratio;      // max over straights and classes of v/u
  double u_inlet;
  int steps;
  int status;
  int status_element;
  double status_value;
};

// Records nothing: the sweep.
struct NullRecorder {
  KOKKOS_INLINE_FUNCTION void station(int, double, int, double, double, const double*, int) const {}
  KOKKOS_INLINE_FUNCTION void element_end(int, double, double, double, const double*, const double*, int) const {}
  KOKKOS_INLINE_FUNCTION void impact(int, const double*, const double*, int) const {}
  KOKKOS_INLINE_FUNCTION void approach(int, const double*, int) const {}
};

// Marches one scenario from inlet to outlet. `rec` sees every station (start of each element,
// every RK4 step, bend exit), the state after every element and every bend's impact operator.
template <class M, class Recorder>
KOKKOS_INLINE_FUNCTION MarchResult march_line(const LineModel<M>& line, const Scenario& sc, const Recorder& rec) {
  const int n = line.n_classes;
  MarchResult r;
  r.status = kMarchOk;
  r.status_element = -1;
  r.status_value = 0.0;
  r.steps = 0;
  r.saltation_margin = 1e300;
  r.saltation_velocity = 0.0;
  r.max_slip_ratio = 0.0;

  StraightParams sp;
  sp.n = n;
  sp.gas = line.gas;
  sp.solids = line.solids;
  sp.g = line.g;
  sp.pipe_d = sc.diameter;
  sp.area = 0.25 * kPi * sc.diameter * sc.diameter;
  sp.rho_inlet = line.gas.inlet_pressure / (line.gas.gas_constant * line.gas.temperature);
  sp.u_inlet = sc.air_flow / sp.area;
  sp.air_mass_flow = sp.rho_inlet * sc.air_flow;
  sp.sin_b = 0.0;
  sp.cos_b = 1.0;
  sp.strand = 0;
  sp.p_start = line.gas.inlet_pressure;
  sp.f = line_friction_factor(sp);
  r.u_inlet = sp.u_inlet;

  double v[kMaxClasses];  // class velocities, m/s
  double p = line.gas.inlet_pressure;
  double dp_total = 0.0;  // summed element by element (keeps the digits of small drops)
  r.mass_in = 0.0;
  for (int i = 0; i < n; ++i) {
    sp.d[i] = line.diameter(i);
    sp.mdot[i] = sc.solids_flow * line.inlet_fraction(i);
    r.mass_in += sp.mdot[i];
    v[i] = line.solids.inlet_velocity;
  }
  double x = 0.0;
  int station = 0;
  int prev_bend = 0;

  for (int e = 0; e < line.n_elements && r.status == kMarchOk; ++e) {
    GasState gs = gas_state(sp, p);
    rec.station(station++, x, e, gs.u, p, v, n);
    if (line.kind(e) == kStraight) {
      const double len = line.geom(e, kLength);
      const int ns = line.steps(e);
      const double h = len / ns;
      sp.sin_b = line.geom(e, kSinIncl);
      sp.cos_b = line.geom(e, kCosIncl);
      sp.strand = prev_bend;
      sp.p_start = p;
      // Rizk saltation check at the entry, with the local mass-mean diameter.
      double mtot = 0.0, dm = 0.0;
      for (int i = 0; i < n; ++i) {
        mtot += sp.mdot[i];
        dm += sp.mdot[i] * sp.d[i];
      }
      if (mtot > 0.0) {
        const double us = rizk_saltation_velocity(mtot / sp.air_mass_flow, 1e3 * dm / mtot, sp.pipe_d, sp.g);
        const double margin = gs.u / us - 1.0;
        if (margin < r.saltation_margin) {
          r.saltation_margin = margin;
          r.saltation_velocity = us;
        }
      }
      double y[kMaxClasses + 1];
      for (int i = 0; i < n; ++i) y[i] = v[i] * v[i];
      y[n] = 0.0;
      for (int k = 0; k < ns; ++k) {
        double vs[kMaxClasses];
        for (int i = 0; i < n; ++i) vs[i] = v[i];
        if (sp.gas.isothermal) {
          // Near choking dp/ds ~ 1/(p - p*), so the singular point lies within this step once
          // p - 2 h dp/ds falls below it: stop here rather than let RK4 step across it.
          double d0[kMaxClasses + 1];
          straight_rhs(sp, k * h, y, d0);
          const double p_choke =
              sp.air_mass_flow * math::sqrt(sp.gas.gas_constant * sp.gas.temperature / kChokeShare) / sp.area;
          if (!(sp.p_start - y[n] - 2.0 * h * d0[n] > p_choke)) {
            r.status = kChoked;
            r.status_element = e;
            r.status_value = x;
            break;
          }
        }
        rk4_step(sp, k * h, h, y);
        ++r.steps;
        x += h;
        bool bad = false;
        for (int i = 0; i <= n; ++i)
          if (!math::isfinite(y[i])) bad = true;
        if (bad) {
          r.status = kNotFinite;
          r.status_element = e;
          r.status_value = x;
          break;
        }
        for (int i = 0; i < n; ++i) {
          if (!(y[i] > 0.0) && sp.mdot[i] > 0.0) {
            r.status = kStalled;
            r.status_element = e;
            r.status_value = x;
          }
          v[i] = y[i] > 0.0 ? math::sqrt(y[i]) : 0.0;
        }
        // Acceleration loss of the step (exact), with the isothermal gas-acceleration factor.
        double acc = 0.0;
        for (int i = 0; i < n; ++i) acc += sp.mdot[i] * (v[i] - vs[i]);
        acc /= sp.area;
        if (sp.gas.isothermal) {
          const GasState ge = gas_state(sp, sp.p_start - y[n]);
          acc /= (1.0 - ge.rho * ge.u * ge.u / (sp.p_start - y[n]));
        }
        y[n] += acc;
        p = sp.p_start - y[n];
        if (!(p > 0.0)) {
          r.status = kPressureLost;
          r.status_element = e;
          r.status_value = p;
        }
        if (r.status == kMarchOk && isothermal_choked(sp.gas, gas_state(sp, p).u)) {
          r.status = kChoked;
          r.status_element = e;
          r.status_value = x;
        }
        if (r.status != kMarchOk) break;
        gs = gas_state(sp, p);
        for (int i = 0; i < n; ++i)
          if (sp.mdot[i] > 0.0) r.max_slip_ratio = math::max(r.max_slip_ratio, v[i] / gs.u);
        rec.station(station++, x, e, gs.u, p, v, n);
      }
      if (r.status != kMarchOk) break;
      dp_total += y[n];
      double ratio[kMaxClasses];
      for (int i = 0; i < n; ++i) {
        const double veq = equilibrium_velocity(sp, gs, i);
        ratio[i] = veq > 0.0 ? v[i] / veq : 0.0;
      }
      rec.approach(e, ratio, n);
      prev_bend = 0;
    } else {
      // Bend: impact of every class at the outer wall with its normal velocity.
      const double sin_a = line.geom(e, kSinImpact), cos_a = line.geom(e, kCosImpact);
      const double theta = line.geom(e, kBendAngle), radius = line.geom(e, kBendRadius);
      double xm[kMaxClasses * kMaxClasses];
      double col[kMaxClasses];
      double vn[kMaxClasses], v1[kMaxClasses];
      for (int j = 0; j < n; ++j) {
        vn[j] = v[j] * sin_a;
        const int st = line.breakage.column(j, vn[j], col);
        if (st != breakage::kColumnOk && sp.mdot[j] > 0.0) {
          r.status = st == breakage::kBelowTable ? kImpactBelowTable
                                                 : (st == breakage::kAboveTable ? kImpactAboveTable : kImpactNegative);
          r.status_element = e;
          r.status_value = vn[j];
          break;
        }
        for (int i = 0; i < n; ++i) xm[i * n + j] = col[i];
        // Tangential velocity kept, normal reduced by e, then sliding under centrifugal action.
        v1[j] = v[j] * math::sqrt(cos_a * cos_a + line.solids.restitution * line.solids.restitution * sin_a * sin_a) *
                math::exp(-line.solids.wall_friction * theta);
      }
      if (r.status != kMarchOk) break;
      rec.impact(e, vn, xm, n);
      double m_new[kMaxClasses];
      kernels::breakage_apply_local(n, xm, sp.mdot, m_new);
      // Fragments leave with their parent's post-bend velocity; class velocity = mass-weighted.
      for (int i = 0; i < n; ++i) {
        double mom = 0.0;
        for (int j = 0; j <= i; ++j) mom += xm[i * n + j] * sp.mdot[j] * v1[j];
        v[i] = m_new[i] > 0.0 ? mom / m_new[i] : v1[i];
      }
      for (int i = 0; i < n; ++i) sp.mdot[i] = m_new[i];
      // Air: friction over the bend's centre-line length plus its minor loss.
      const double dpb = (gs.f * theta * radius / sp.pipe_d + line.geom(e, kLossCoefficient)) * 0.5 * gs.rho * gs.u * gs.u;
      dp_total += dpb;
      p -= dpb;
      x += theta * radius;
      if (!(p > 0.0)) {
        r.status = kPressureLost;
        r.status_element = e;
        r.status_value = p;
        break;
      }
      gs = gas_state(sp, p);
      if (isothermal_choked(sp.gas, gs.u)) {
        r.status = kChoked;
        r.status_element = e;
        r.status_value = x;
        break;
      }
      rec.station(station++, x, e, gs.u, p, v, n);
      prev_bend = 1;
    }
    rec.element_end(e, x, gas_state(sp, p).u, p, sp.mdot, v, n);
  }
  r.mass_out = 0.0;
  for (int i = 0; i < n; ++i) {
    r.m_out[i] = sp.mdot[i];
    r.v_out[i] = v[i];
    r.mass_out += sp.mdot[i];
  }
  r.p_out = p;
  r.pressure_drop = dp_total;
  r.dust_fraction = r.mass_out > 0.0 ? sp.mdot[n - 1] / r.mass_out : 0.0;
  return r;
}

}  // namespace granflow::conveying
