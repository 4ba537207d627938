// SPDX-License-Identifier: BSD-3-Clause
// The generic transport scene: size-class fractions advected by a prescribed velocity field
// (uniform or solid-body rotation) on any supported mesh. The first case a new user runs.
#pragma once

#include "scenes/scene.hpp"

namespace granflow {

std::unique_ptr<Scene> make_advect_scene(const CaseNode& root);

}  // namespace granflow
