// SPDX-License-Identifier: BSD-3-Clause
// The process chain (src/README.md): bin discharge -> pneumatic conveyor -> bag storage in one run.
// Each stage is an ordinary case file (runnable alone); the chain maps the bin's outlet product
// onto the conveyor's inlet classes and the conveyor's outlet distribution into the bag material.
#pragma once

#include "scenes/scene.hpp"

namespace granflow {

std::unique_ptr<Scene> make_process_chain_scene(const CaseNode& root);

}  // namespace granflow
