// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: arbitrary bytes as a Gmsh .msh file through the reader and the mesh builder.
// Only granflow::MeshError may escape.
#include <Kokkos_Core.hpp>

#include <cstdint>
#include <string>

#include "core/error.hpp"
#include "core/gmsh_reader.hpp"
#include "core/mesh.hpp"

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  Kokkos::initialize(*argc, *argv);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 1 << 18) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    granflow::MeshSource src = granflow::parse_gmsh(text, "fuzz.msh");
    if (src.n_cells() <= 20000) granflow::build_mesh(src);
  } catch (const granflow::MeshError&) {
  }
  return 0;
}
