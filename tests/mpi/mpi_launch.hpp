// SPDX-License-Identifier: BSD-3-Clause
// Launching the binary or a worker under mpiexec from a (1-process) test: oversubscribed, allowed
// to run as root (CI containers), output captured.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace mpitest {

struct Result {
  int rc = -1;
  std::string output;  // stdout and stderr
};

inline void set_mpi_env() {
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  // No CMA/ptrace single-copy in containers; shared memory stays on.
  ::setenv("OMPI_MCA_btl_vader_single_copy_mechanism", "none", 0);
}

inline Result run(const std::string& cmd) {
  Result r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p)) r.output += buf.data();
  const int st = ::pclose(p);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
  return r;
}

// `mpiexec -n ranks --oversubscribe <what>`, or `<what>` alone for ranks == 0 (no launcher).
inline Result launch(int ranks, const std::string& what, const std::string& env = "") {
  set_mpi_env();
  const std::string pre = env.empty() ? "" : "env " + env + " ";
  if (ranks == 0) return run(pre + what);
  return run(pre + std::string(GRANFLOW_MPIEXEC) + " -n " + std::to_string(ranks) + " --oversubscribe " + what);
}

}  // namespace mpitest
