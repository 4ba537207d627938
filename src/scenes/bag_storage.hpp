// SPDX-License-Identifier: BSD-3-Clause
// The bag_storage scene: moisture-migration caking of bulk solids stored in a bag under a
// day/night ambient temperature cycle (Christakis et al. §2.3, §3.3; src/README.md).
#pragma once

#include "scenes/scene.hpp"

namespace granflow {

std::unique_ptr<Scene> make_bag_storage_scene(const CaseNode& root);

}  // namespace granflow
