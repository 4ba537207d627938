// SPDX-License-Identifier: BSD-3-Clause
// Progress line on stderr.
#include "io/progress.hpp"

#include <cstdio>

namespace granflow {

Progress::Progress(std::string what, double t_end, bool enabled)
    : what_(std::move(what)), t_end_(t_end), enabled_(enabled) {
  start_ = last_ = std::chrono::steady_clock::now();
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::update(double t, double dt, long step) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since_last = std::chrono::duration<double>(now - last_).count();
  const double total = std::chrono::duration<double>(now - start_).count();
  if (total < 2.0 || since_last < 0.5) return;
  const double rate = (step - last_step_) / since_last;
  const double frac = t_end_ > 0 ? t / t_end_ : 0;
  const double eta = frac > 0 ? total * (1 - frac) / frac : 0;
  std::fprintf(stderr, "\r%s: t = %.4g / %.4g s  dt = %.3g s  %.0f steps/s  ETA %.0f s   ", what_.c_str(), t, t_end_,
               dt, rate, eta);
  std::fflush(stderr);
  printed_ = true;
  last_ = now;
  last_step_ = step;
}

void Progress::finish() {
  if (printed_) std::fprintf(stderr, "\n");
  printed_ = false;
}

}  // namespace granflow
