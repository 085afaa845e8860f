#include "common/files.h"

#include <filesystem>

#include <gtest/gtest.h>

namespace cimarl {
namespace {

TEST(Files, AtomicWriteReplacesAndLeavesNoTemp) {
  const auto dir = std::filesystem::temp_directory_path() / "cimarl_files_test";
  std::filesystem::remove_all(dir);
  make_dirs(dir.string());
  const std::string path = (dir / "a.bin").string();
  write_file_atomic(path, "first");
  write_file_atomic(path, std::string("sec\0nd", 6));
  EXPECT_EQ(read_file(path), std::string("sec\0nd", 6));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  std::filesystem::remove_all(dir);
}

TEST(Files, ErrorsNameThePath) {
  try {
    read_file("/nonexistent/cimarl/x");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cimarl/x"), std::string::npos);
  }
  try {
    write_file_atomic("/nonexistent/cimarl/y", "z");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cimarl/y"), std::string::npos);
  }
}

}  // namespace
}  // namespace cimarl
