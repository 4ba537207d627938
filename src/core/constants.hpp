// SPDX-License-Identifier: BSD-3-Clause
// The physical and mathematical constants every layer shares (π, standard gravity, degree
// conversions) and the relative tolerance the time loops compare times with. Each is defined here
// once; a model's own coefficients stay next to the model that reads them, with their sources.
#pragma once

#include <Kokkos_Core.hpp>

namespace granflow {

// π to the precision of a double.
constexpr double kPi = 3.14159265358979323846;

// Standard acceleration of gravity, m/s² (3rd CGPM, 1901). Every model that needs g uses this
// value unless its case sets one.
constexpr double kStandardGravity = 9.80665;

// Degrees to radians and back, written as (x π) / 180 and (x 180) / π so that every caller rounds
// alike.
KOKKOS_INLINE_FUNCTION constexpr double deg_to_rad(double deg) { return deg * kPi / 180.0; }
KOKKOS_INLINE_FUNCTION constexpr double rad_to_deg(double rad) { return rad * 180.0 / kPi; }

// Relative tolerance of the time loops' comparisons of a time with an output or end time: a time
// within this fraction of its target counts as reached (sums of steps round by a few ulps).
constexpr double kTimeRelTol = 1e-12;

}  // namespace granflow
