// SPDX-License-Identifier: BSD-3-Clause
// Kernel launch cost: wall time of one parallel_for (y = y + a x) and one parallel_reduce (x . y,
// returned to the host) over n cells, n = 40 (the extremes table's bag strip) up to 1e6, on the
// default execution space and, where Kokkos::Serial is enabled and can read the default memory
// space (an OpenMP build), on Serial too; also one same-space deep_copy of n doubles. A tiny
// kernel's time is its launch (fork/join, fence) cost: what the bag model's ~10 kernels per CG
// iteration pay per step. The largest size is bandwidth-bound and is compared with the STREAM
// triad measured in the same process.
// Usage: bench_launch [--tiny]  (tiny: a few sizes and fewer repetitions; registered in ctest)
#include <algorithm>
#include <cstdio>
#include <type_traits>
#include <string>
#include <vector>

#include "bench_common.hpp"

using namespace granflow;

namespace {

struct Times {
  double for_us = 0, reduce_us = 0, copy_us = 0;
};

// Best of `reps` blocks of `launches` back-to-back launches, per launch, in microseconds.
template <class Exec>
Times measure(const Exec& exec, Index n, int launches, int reps) {
  Kokkos::View<Real*, Layout, MemSpace> x(GF_LABEL("bench::launch_x"), n), y(GF_LABEL("bench::launch_y"), n),
      z(GF_LABEL("bench::launch_z"), n);
  Kokkos::deep_copy(x, 1.0);
  Kokkos::deep_copy(y, 0.0);
  const Kokkos::RangePolicy<Exec> policy(exec, 0, n);
  Times t;
  t.for_us = 1e6 / launches * perf::time_best(reps, [&] {
    for (int k = 0; k < launches; ++k)
      Kokkos::parallel_for(
          GF_LABEL("bench::launch_axpy"), policy, KOKKOS_LAMBDA(Index i) { y(i) += 1e-3 * x(i); });
    exec.fence();
  });
  Real sink = 0;
  t.reduce_us = 1e6 / launches * perf::time_best(reps, [&] {
    for (int k = 0; k < launches; ++k) {
      Real s = 0;
      Kokkos::parallel_reduce(
          GF_LABEL("bench::launch_dot"), policy, KOKKOS_LAMBDA(Index i, Real & a) { a += x(i) * y(i); }, s);
      sink += s;  // a scalar result is on the host when parallel_reduce returns
    }
  });
  t.copy_us = 1e6 / launches * perf::time_best(reps, [&] {
    for (int k = 0; k < launches; ++k) Kokkos::deep_copy(exec, z, y);
    exec.fence();
  });
  if (sink < 0) std::printf("(impossible %g)\n", sink);
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  const bool tiny = perf::has_flag(argc, argv, "--tiny");
  Kokkos::initialize(argc, argv);
  {
    const double triad = perf::stream_triad_bandwidth(tiny ? (1u << 20) : (1u << 24), tiny ? 3 : 10);
    std::printf("bench_launch: backend %s, %d threads; STREAM triad (same process): %.2f GB/s\n", ExecSpace::name(),
                static_cast<int>(ExecSpace().concurrency()), triad / 1e9);
    const std::vector<Index> sizes = tiny ? std::vector<Index>{40, 10000} : std::vector<Index>{40, 125, 1250, 10000, 100000, 1000000};
    std::printf("%-10s %9s %12s %12s %12s  %s\n", "space", "cells", "for us", "reduce us", "copy us", "for GB/s (24 B/cell)");
    auto row = [&](const char* space, Index n, const Times& t) {
      std::printf("%-10s %9d %12.3f %12.3f %12.3f  %.2f = %.3f x triad\n", space, n, t.for_us, t.reduce_us, t.copy_us,
                  24.0 * n / (t.for_us * 1e3), 24.0 * n / (t.for_us * 1e-6) / triad);
    };
    for (const Index n : sizes) {
      // Enough launches per block that a block lasts ~10 ms at 1 us per launch, fewer for big n.
      const int launches = tiny ? 200 : (n <= 10000 ? 10000 : std::max(10, 100000000 / n));
      const int reps = tiny ? 2 : 5;
      row(ExecSpace::name(), n, measure(ExecSpace(), n, launches, reps));
#if defined(KOKKOS_ENABLE_SERIAL)
      if constexpr (!std::is_same_v<ExecSpace, Kokkos::Serial> &&
                    Kokkos::SpaceAccessibility<Kokkos::Serial, MemSpace>::accessible)
        row("Serial", n, measure(Kokkos::Serial(), n, launches, reps));
#endif
    }
  }
  Kokkos::finalize();
  return 0;
}
