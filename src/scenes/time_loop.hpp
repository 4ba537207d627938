// SPDX-License-Identifier: BSD-3-Clause
// The time loop every time-stepping scene runs (advect, bag_storage, bin_discharge): restart from
// the newest valid checkpoint or a fresh start, the step loop with its max-steps guard and
// progress line, checkpoints and signals at the end of each step, the diagnostic checkpoint on
// numerical trouble, and the loop's wall time. A scene supplies only its physics through
// TimeStepped: how far the next step goes, the step itself, what follows a step (guards,
// monitors, fields), and its state for checkpoints.
#pragma once

#include <string>

#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "scenes/scene.hpp"

namespace granflow {

class Comm;
struct Mesh;

class TimeStepped {
 public:
  virtual ~TimeStepped() = default;
  // A fresh start (no checkpoint): the initial outputs.
  virtual void start() = 0;
  // Everything later steps and outputs read, named once: the same call saves a checkpoint and
  // restores one (after the driver has taken its step count and time from it).
  virtual void visit(StateArchive& a) = 0;
  // Whether the loop goes on at time t.
  virtual bool more(double t) const = 0;
  // One step from t (the step about to be taken is number step + 1): returns the time it reaches.
  virtual double advance(double t, long step) = 0;
  // After the step that reached t (now step steps in all, the last of length dt): guards, outputs.
  // Returns false to end the loop early.
  virtual bool after_step(double t, long step, double dt) = 0;
  // The message a numerical failure of a step is reported (and its diagnostic written) with.
  virtual std::string explain(const NumericalError& e) const { return e.what(); }
};

// What the loop state of a scene on a mesh starts with: the mesh (this rank's), the ranks that
// run together and the number of size classes.
struct MeshLoop : TimeStepped {
  MeshLoop(const Mesh& mesh, const Comm& ranks, int classes) : m(mesh), comm(ranks), nk(classes) {}
  const Mesh& m;
  const Comm& comm;
  int nk;
};

struct TimeLoopOptions {
  CheckpointSetup checkpoint;  // Scene::checkpoint_setup(ctx)
  std::string scene;      // names the progress line and the max-steps error
  double t_end = 0;       // the progress line's end time
  long max_steps = 0;     // a step beyond it is a NumericalError
  const Comm* comm = nullptr;  // ranks that run the loop together (barrier, wall time); null: one
};

struct TimeLoopResult {
  double t = 0;              // the time reached
  long steps = 0;            // steps in all, including those before a restart
  long steps_this_run = 0;   // steps taken by this process (after the restart)
  double loop_wall_s = 0;    // from a barrier before the first step to the slowest rank's end
};

// Runs the loop to its end (more() false, after_step false). Collective over opt.comm. Throws
// NumericalError (after writing the diagnostic checkpoint), Interrupted after a signal.
TimeLoopResult run_time_loop(const RunContext& ctx, const TimeLoopOptions& opt, TimeStepped& scene);

}  // namespace granflow
