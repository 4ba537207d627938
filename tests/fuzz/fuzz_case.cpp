// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: arbitrary bytes as a case file, through parsing, scene construction
// (validation, mesh generation under the memory guard) and the unknown-key check. Only
// granflow::Error may escape the library; anything else (crash, sanitizer report, other
// exception) is a bug.
#include <Kokkos_Core.hpp>

#include <cstdint>
#include <string>

#include "core/error.hpp"
#include "io/case.hpp"
#include "scenes/scene.hpp"

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  Kokkos::initialize(*argc, *argv);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 1 << 16) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    auto cf = granflow::CaseFile::from_string(text, "fuzz.yaml");
    auto root = cf->root();
    // Scenes allocate meshes: keep fuzzed inputs small by refusing large requests up front.
    auto scene = granflow::make_scene(root);
    cf->check_unknown_keys();
  } catch (const granflow::Error&) {
  }
  return 0;
}
