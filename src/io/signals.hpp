// SPDX-License-Identifier: BSD-3-Clause
// SIGINT/SIGTERM for runs with a time loop: the handler only records the signal number
// (async-signal-safe); the time loop polls interrupt_signal() at the end of a step, writes a final
// checkpoint and stops (io/checkpoint.hpp). SA_RESETHAND: a second signal kills at once.
#pragma once

namespace granflow {

// Installs the handlers (nested calls count; the last restore puts the previous ones back).
void install_interrupt_handlers();
void restore_interrupt_handlers();
int interrupt_signal();  // 0, or SIGINT/SIGTERM once received
void clear_interrupt_signal();

}  // namespace granflow
