// SPDX-License-Identifier: BSD-3-Clause
// The bin_discharge scene (paper §3.1, src/README.md): a flat-bottomed bin filled with a segregated
// size mixture empties in core flow through a central orifice; the kinematic bulk-flow model
// moves the material, the segregation drifts act where it shears, and the outlet composition,
// the stagnant zone and the free surface are reported.
#pragma once

#include "scenes/scene.hpp"

namespace granflow {

std::unique_ptr<Scene> make_bin_discharge_scene(const CaseNode& root);

}  // namespace granflow
