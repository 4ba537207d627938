// SPDX-License-Identifier: BSD-3-Clause
// The shared time loop (see time_loop.hpp).
#include "scenes/time_loop.hpp"

#include <chrono>

#include "core/comm.hpp"
#include "io/progress.hpp"

namespace granflow {

TimeLoopResult run_time_loop(const RunContext& ctx, const TimeLoopOptions& opt, TimeStepped& scene) {
  Checkpointer ck(opt.checkpoint);
  auto save = [&scene](CheckpointState& s) {
    StateArchive a = StateArchive::saving_into(s);
    scene.visit(a);
  };
  TimeLoopResult r;
  if (auto c = ck.restore()) {
    r.steps = c->step;
    r.t = c->time;
    StateArchive a = StateArchive::restoring_from(c->state, c->path);
    scene.visit(a);
  } else {
    scene.start();
  }
  Progress prog(opt.scene, opt.t_end, ctx.progress);
  if (opt.comm) opt.comm->barrier();
  const auto t0 = std::chrono::steady_clock::now();
  const long step0 = r.steps;
  try {
    while (scene.more(r.t)) {
      if (r.steps >= opt.max_steps)
        throw NumericalError(opt.scene + ": time.max_steps = " + std::to_string(opt.max_steps) +
                             " reached before time.end_s");
      const double t_new = scene.advance(r.t, r.steps);
      const double dt = t_new - r.t;
      r.t = t_new;
      ++r.steps;
      const bool go_on = scene.after_step(r.t, r.steps, dt);
      prog.update(r.t, dt, r.steps);
      if (!go_on) break;
      ck.end_of_step(r.steps, r.t, save);
    }
  } catch (const NumericalError& e) {
    // Collective: a guard's failure is raised on every rank alike.
    const std::string msg = scene.explain(e);
    ck.write_diagnostic(r.steps, r.t, save, msg);
    if (msg == e.what()) throw;
    throw NumericalError(msg);
  }
  prog.finish();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.loop_wall_s = opt.comm ? opt.comm->max(wall) : wall;
  r.steps_this_run = r.steps - step0;
  return r;
}

}  // namespace granflow
