// SPDX-License-Identifier: BSD-3-Clause
// The pneumatic_conveyor scene (Christakis et al. §2.2, §3.2; src/README.md): size distribution after every bend,
// air and particle velocities, pressure drop and dust of a dilute-phase conveyor, plus an optional
// design sweep (all scenarios in one Kokkos parallel_for).
#pragma once

#include "scenes/scene.hpp"

namespace granflow {

std::unique_ptr<Scene> make_pneumatic_conveyor_scene(const CaseNode& root);

}  // namespace granflow
