// Being written: the transport scene (lands with the transport kernels).
#include "scenes/advect.hpp"

#include "core/error.hpp"

namespace granflow {
std::unique_ptr<Scene> make_advect_scene(const CaseNode& root) {
  root.fail("scene", "the advect scene is not built yet in this revision");
}
}  // namespace granflow
