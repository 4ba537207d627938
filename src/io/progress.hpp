// SPDX-License-Identifier: BSD-3-Clause
// One updating progress line (simulated time, dt, steps/s, ETA) for runs longer than a few
// seconds; silent on short runs and when stderr is not a terminal unless forced.
#pragma once

#include <chrono>
#include <string>

namespace granflow {

class Progress {
 public:
  Progress(std::string what, double t_end, bool enabled);
  // Call every step; prints at most every 0.5 s, and only after the first 2 s of wall time.
  void update(double t, double dt, long step);
  void finish();
  double elapsed_s() const;

 private:
  std::string what_;
  double t_end_;
  bool enabled_;
  bool printed_ = false;
  std::chrono::steady_clock::time_point start_, last_;
  long last_step_ = 0;
};

}  // namespace granflow
