// SPDX-License-Identifier: BSD-3-Clause
// Shared pieces of the perf/ drivers: wall-clock timing with fences on both sides, and the STREAM
// triad bandwidth of this machine measured in the same process (the limit every rate is compared to).
#pragma once

#include <chrono>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <functional>
#include <map>
#include <utility>
#include <vector>
#include <string>

#include "core/types.hpp"

#include <impl/Kokkos_Profiling.hpp>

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

// Installs (or, with nullptr, removes) the Kokkos Tools callbacks at the begin and end of every
// parallel_for, parallel_reduce and parallel_scan.
inline void set_kernel_callbacks(Kokkos_Profiling_beginFunction begin, Kokkos_Profiling_endFunction end) {
  namespace kt = Kokkos::Tools::Experimental;
  kt::set_begin_parallel_for_callback(begin);
  kt::set_begin_parallel_reduce_callback(begin);
  kt::set_begin_parallel_scan_callback(begin);
  kt::set_end_parallel_for_callback(end);
  kt::set_end_parallel_reduce_callback(end);
  kt::set_end_parallel_scan_callback(end);
}

// Kernel launches (parallel_for / reduce / scan, Kokkos' own included) and deep copies counted
// through the Kokkos Tools callbacks while one object is alive (one at a time).
class LaunchCounter {
 public:
  LaunchCounter() {
    kernels_ = copies_ = 0;
    set_kernel_callbacks(&on_kernel, nullptr);
    Kokkos::Tools::Experimental::set_begin_deep_copy_callback(&on_copy);
  }
  ~LaunchCounter() {
    set_kernel_callbacks(nullptr, nullptr);
    Kokkos::Tools::Experimental::set_begin_deep_copy_callback(nullptr);
  }
  LaunchCounter(const LaunchCounter&) = delete;
  LaunchCounter& operator=(const LaunchCounter&) = delete;
  long kernels() const { return kernels_; }
  long copies() const { return copies_; }

 private:
  static void on_kernel(const char*, uint32_t, uint64_t*) { ++kernels_; }
  static void on_copy(Kokkos_Profiling_SpaceHandle, const char*, const void*, Kokkos_Profiling_SpaceHandle, const char*, const void*,
                      uint64_t) {
    ++copies_;
  }
  static inline long kernels_ = 0, copies_ = 0;
};

// Wall time per kernel name (fenced at each kernel's end, so valid on asynchronous backends too)
// through the Kokkos Tools callbacks while one object is alive; print() lists them, largest first.
class KernelTimer {
 public:
  KernelTimer() {
    names().clear();
    start().clear();
    totals().clear();
    set_kernel_callbacks(&on_begin, &on_end);
  }
  ~KernelTimer() { set_kernel_callbacks(nullptr, nullptr); }
  KernelTimer(const KernelTimer&) = delete;
  KernelTimer& operator=(const KernelTimer&) = delete;
  // Seconds and launches per name, per call of the timed work (`calls` of them were made).
  void print(const char* title, long calls) const {
    std::vector<std::pair<std::string, std::pair<double, long>>> v(totals().begin(), totals().end());
    std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second.first > b.second.first; });
    double sum = 0;
    for (const auto& e : v) sum += e.second.first;
    std::printf("  kernels of %s (per call): %.3f ms in all\n", title, 1e3 * sum / calls);
    for (const auto& e : v)
      std::printf("    %-46s %8.3f ms %5.1f %%  %4.1f launches\n", e.first.c_str(), 1e3 * e.second.first / calls,
                  100 * e.second.first / sum, static_cast<double>(e.second.second) / calls);
  }

 private:
  using Clock = std::chrono::steady_clock;
  static std::vector<std::string>& names() {
    static std::vector<std::string> v;
    return v;
  }
  static std::vector<Clock::time_point>& start() {
    static std::vector<Clock::time_point> v;
    return v;
  }
  static std::map<std::string, std::pair<double, long>>& totals() {
    static std::map<std::string, std::pair<double, long>> m;
    return m;
  }
  static void on_begin(const char* name, uint32_t, uint64_t* id) {
    *id = names().size();
    names().emplace_back(name);
    start().push_back(Clock::now());
  }
  static void on_end(uint64_t id) {
    Kokkos::fence();
    auto& t = totals()[names()[id]];
    t.first += std::chrono::duration<double>(Clock::now() - start()[id]).count();
    ++t.second;
  }
};

// Launches of one call of f: {kernels, deep copies}.
inline std::pair<long, long> launches_of(const std::function<void()>& f) {
  LaunchCounter c;
  f();
  Kokkos::fence();
  return {c.kernels(), c.copies()};
}

}  // namespace granflow::perf
