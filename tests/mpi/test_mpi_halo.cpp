// SPDX-License-Identifier: BSD-3-Clause
// Halo exchange with a known pattern on 2, 3 and 4 ranks (METIS and block partitions): the worker
// checks every ghost against its owner's global id and the local meshes against the global one.
#include <gtest/gtest.h>

#include "mpi_launch.hpp"

namespace {
int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

void expect_halo_ok(int ranks, const std::string& env = "") {
  const auto r = mpitest::launch(ranks, GRANFLOW_HALO_WORKER, env);
  EXPECT_EQ(r.rc, 0) << r.output;
  EXPECT_EQ(count(r.output, "halo ok rank"), ranks) << r.output;
}
}  // namespace

TEST(MpiHalo, KnownPatternTwoRanks) { expect_halo_ok(2); }
TEST(MpiHalo, KnownPatternThreeRanks) { expect_halo_ok(3); }
TEST(MpiHalo, KnownPatternFourRanks) { expect_halo_ok(4); }
TEST(MpiHalo, KnownPatternThreeRanksBlockPartition) { expect_halo_ok(3, "GRANFLOW_PARTITION=block"); }
