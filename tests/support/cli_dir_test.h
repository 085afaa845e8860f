// A gtest fixture for tests of the cimarl commands: a fresh directory per test case under
// the system's temp directory, named after the process and the case (so parallel ctest
// processes never share one), removed afterwards.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "common/files.h"

namespace cimarl::testing {

class CliDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (std::filesystem::temp_directory_path() /
            ("cimarl_cli_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->test_suite_name() + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    std::filesystem::remove_all(dir_);
    make_dirs(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  // Writes `text` to dir_/name (creating the folders on the way) and returns the path.
  std::string write(const std::string& name, const std::string& text) {
    std::string path = dir_ + "/" + name;
    make_dirs(std::filesystem::path(path).parent_path().string());
    write_file_atomic(path, text);
    return path;
  }
  std::string dir_;
};

}  // namespace cimarl::testing
