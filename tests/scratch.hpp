// SPDX-License-Identifier: BSD-3-Clause
// Per-process scratch folders for tests that write files: <tmp>/<prefix>_<pid>/<tag>, emptied
// when handed out, and the whole <prefix>_<pid> removed after a run in which every test passed
// (kept for inspection after a failure).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>
#include <utility>

namespace granflow_test {

inline std::filesystem::path scratch_root(const std::string& prefix) {
  return std::filesystem::temp_directory_path() / (prefix + "_" + std::to_string(::getpid()));
}

// <root>/tag, removed if it exists; its parent exists (the folder itself is left to the caller:
// a run creates its own output folder).
inline std::filesystem::path scratch_path(const std::string& prefix, const std::string& tag) {
  const std::filesystem::path p = scratch_root(prefix) / tag;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p.parent_path());
  return p;
}

// Register once per test file: ::testing::AddGlobalTestEnvironment(new ScratchCleanup("prefix")).
class ScratchCleanup : public ::testing::Environment {
 public:
  explicit ScratchCleanup(std::string prefix) : prefix_(std::move(prefix)) {}
  void TearDown() override {
    if (::testing::UnitTest::GetInstance()->Passed()) {
      std::error_code ec;
      std::filesystem::remove_all(scratch_root(prefix_), ec);
    }
  }

 private:
  std::string prefix_;
};

}  // namespace granflow_test
