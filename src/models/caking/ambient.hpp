// SPDX-License-Identifier: BSD-3-Clause
// Ambient temperature as a function of time for the bag's outer surface: constant, day/night
// square wave (instantaneous switch), sine, or a piecewise-linear time series. Host-side.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/constants.hpp"
#include "core/types.hpp"
#include "models/caking/psychrometrics.hpp"

namespace granflow::caking {

struct AmbientSchedule {
  enum class Kind { Constant, Square, Sine, Series };
  Kind kind = Kind::Constant;
  Real value_c = 20;                        // constant
  Real high_c = 40, low_c = 10;             // square
  Real period_s = 86400, high_fraction = 0.5;
  bool start_high = true;
  Real mean_c = 25, amplitude_c = 15, phase_s = 0;  // sine: mean + amp sin(2 pi (t - phase)/period)
  std::vector<Real> times_s, temps_c;       // series (piecewise linear, held beyond the ends)

  Real temperature_c(Real t) const {
    switch (kind) {
      case Kind::Constant: return value_c;
      case Kind::Square: {
        const Real ph = t - period_s * std::floor(t / period_s);
        const bool first = ph < high_fraction * period_s;
        return (first == start_high) ? high_c : low_c;
      }
      case Kind::Sine: return mean_c + amplitude_c * std::sin(2.0 * kPi * (t - phase_s) / period_s);
      case Kind::Series: {
        if (t <= times_s.front()) return temps_c.front();
        if (t >= times_s.back()) return temps_c.back();
        const auto it = std::upper_bound(times_s.begin(), times_s.end(), t);
        const std::size_t j = static_cast<std::size_t>(it - times_s.begin());
        const Real w = (t - times_s[j - 1]) / (times_s[j] - times_s[j - 1]);
        return (1 - w) * temps_c[j - 1] + w * temps_c[j];
      }
    }
    return value_c;
  }
  Real temperature_k(Real t) const { return temperature_c(t) + kelvin_offset; }

  // First time strictly after t where the schedule has a kink or jump (steps end there), or +inf.
  Real next_event_after(Real t) const {
    const Real eps = 1e-9 * std::max(1.0, std::fabs(t));
    if (kind == Kind::Square) {
      const Real base = period_s * std::floor(t / period_s);
      for (int k = 0; k < 3; ++k) {
        const Real c0 = base + k * period_s, c1 = c0 + high_fraction * period_s;
        if (c0 > t + eps) return c0;
        if (c1 > t + eps) return c1;
      }
    } else if (kind == Kind::Series) {
      for (Real ts : times_s)
        if (ts > t + eps) return ts;
    }
    return std::numeric_limits<Real>::infinity();
  }
};

}  // namespace granflow::caking
