// SPDX-License-Identifier: BSD-3-Clause
// GoogleTest entry point that brackets all tests with Kokkos::initialize/finalize.
#include <Kokkos_Core.hpp>
#include <gtest/gtest.h>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  Kokkos::initialize(argc, argv);
  int rc = 0;
  { rc = RUN_ALL_TESTS(); }
  Kokkos::finalize();
  return rc;
}
