// SPDX-License-Identifier: BSD-3-Clause
// Shared pieces of the perf/ drivers: wall-clock timing with fences on both sides, and the STREAM
// triad bandwidth of this machine measured in the same process (the limit every rate is compared to).
#pragma once

#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>

#include "core/types.hpp"

namespace granflow::perf {

inline bool has_flag(int argc, char** argv, const char* flag) {
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], flag) == 0) return true;
  return false;
}

// Best-of-`reps` seconds per call of f (fenced so asynchronous backends are timed fully).
inline double time_best(int reps, const std::function<void()>& f) {
  double best = 1e300;
  for (int r = 0; r < reps; ++r) {
    Kokkos::fence();  // start from an idle device
    const auto t0 = std::chrono::steady_clock::now();
    f();
    Kokkos::fence();  // include all launched work
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

// STREAM triad a = b + s c on n doubles; returns bytes/s counting 24 bytes per element.
inline double stream_triad_bandwidth(std::size_t n, int reps = 5) {
  Kokkos::View<double*, MemSpace> a(GF_LABEL("stream_a"), n), b(GF_LABEL("stream_b"), n), c(GF_LABEL("stream_c"), n);
  Kokkos::deep_copy(b, 1.0);
  Kokkos::deep_copy(c, 2.0);
  const double s = 3.0;
  const double t = time_best(reps, [&] {
    Kokkos::parallel_for(
        GF_LABEL("stream_triad"), Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const std::size_t i) { a(i) = b(i) + s * c(i); });
  });
  return 24.0 * static_cast<double>(n) / t;
}

}  // namespace granflow::perf
