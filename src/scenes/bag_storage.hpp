// The bag_storage scene: moisture-migration caking of bulk solids stored in a bag under a
// day/night ambient temperature cycle (seed §2.3, §3.3; DESIGN §7).
#pragma once

#include "scenes/scene.hpp"

namespace granflow {

std::unique_ptr<Scene> make_bag_storage_scene(const CaseNode& root);

}  // namespace granflow
