// SPDX-License-Identifier: BSD-3-Clause
// The interrupt flag and its handlers (see signals.hpp).
#include "io/signals.hpp"

#include <csignal>
#include <cstring>

namespace granflow {

namespace {

volatile std::sig_atomic_t g_signal = 0;
struct sigaction g_old_int, g_old_term;
int g_installed = 0;

extern "C" void granflow_on_signal(int sig) { g_signal = sig; }

}  // namespace

void install_interrupt_handlers() {
  if (g_installed++ > 0) return;
  struct sigaction sa;
  std::memset(&sa, 0, sizeof(sa));
  sa.sa_handler = granflow_on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // a second signal terminates at once
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

void restore_interrupt_handlers() {
  if (g_installed == 0 || --g_installed > 0) return;
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

int interrupt_signal() { return static_cast<int>(g_signal); }
void clear_interrupt_signal() { g_signal = 0; }

}  // namespace granflow
