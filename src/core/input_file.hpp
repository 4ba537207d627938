// SPDX-License-Identifier: BSD-3-Clause
// The one reader of input files (case, material, process-chain stage, impact table, mesh): opens
// without blocking (a FIFO cannot hang the run), refuses anything that is not a regular file
// (folder, FIFO, device, socket; a symlink counts as what it points to), and checks the size
// against the kind's limit before reading exactly that many bytes. In core/ because the Gmsh
// reader (src/core/gmsh_reader.cpp) uses it; every error names the file and why.
#pragma once

#include <cstdint>
#include <string>

namespace granflow {

enum class InputKind { Case, Material, Stage, ImpactTable, Mesh };

// Largest file of each kind that is read (README, "Case files"): YAML files 4 MiB, impact tables
// 16 MiB, meshes 4 GiB or half the machine's memory, whichever is less.
std::uint64_t input_size_limit(InputKind kind);
const char* input_kind_name(InputKind kind);  // "case file", "material file", ...

// "" when `path` (followed through symlinks) is a regular file, else why not: "is a folder",
// "is a FIFO (named pipe)", "is a character device", "does not exist", ...
std::string not_a_regular_file(const std::string& path);

// The whole file. Throws InputError (MeshError for InputKind::Mesh) whose message starts with
// `path` and says what is wrong; never blocks on a FIFO and never reads past the limit.
std::string read_input_file(const std::string& path, InputKind kind);

}  // namespace granflow
