// SPDX-License-Identifier: BSD-3-Clause
// Error types that say what failed and where: input (file, key path, allowed range), mesh
// (file, cell), numerical trouble (field, cell, position, time). All derive from granflow::Error.
#pragma once

#include <stdexcept>
#include <string>

namespace granflow {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Bad case file or command-line value. The message already names the file and key path.
struct InputError : Error {
  using Error::Error;
};

// Mesh that cannot be used (bad file, inverted or open cell, duplicate face).
struct MeshError : Error {
  using Error::Error;
};

// NaN/Inf, negative fraction, overfull cell, failed linear solve: the run cannot go on.
struct NumericalError : Error {
  using Error::Error;
};

// Output that cannot be written (unwritable folder, full disk, existing run folder).
struct OutputError : Error {
  using Error::Error;
};

// An output failure raised alike on every rank of a multi-rank run (rank 0 failed to write a
// shared file and told the others): reported once, no MPI_Abort needed.
struct SharedOutputError : OutputError {
  using OutputError::OutputError;
};

// SIGINT/SIGTERM: the time loop wrote a final checkpoint and stopped (CLI exit code 5).
struct Interrupted : Error {
  using Error::Error;
};

}  // namespace granflow
