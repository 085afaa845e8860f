// Runs the independent ROS 2 codecs of tests/ros2/js/ (Node.js, npm packages installed by
// deploy/install-deps.sh into tests/ros2/js/node_modules), bounded in time.
#pragma once

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/support/run_cli.h"

namespace cimarl::ros2::testing {

inline std::string js_dir() { return std::string(CIMARL_SOURCE_DIR) + "/tests/ros2/js"; }

// Empty if Node and the packages are there, else what is missing.
inline std::string node_missing() {
  if (std::system("command -v node >/dev/null 2>&1") != 0) return "node is not installed";
  struct stat st;
  const std::string modules = js_dir() + "/node_modules/@foxglove/rosmsg2-serialization";
  if (::stat(modules.c_str(), &st) != 0) {
    return modules + " is missing: run deploy/install-deps.sh (npm ci in tests/ros2/js)";
  }
  return "";
}

using NodeResult = ::cimarl::testing::RunResult;

// `node tests/ros2/js/<script> <args>`, at most 120 s.
inline NodeResult run_node(const std::string& script, const std::string& args) {
  return ::cimarl::testing::run_shell("timeout 120 node " + js_dir() + "/" + script + " " + args);
}

inline std::string temp_dir(const std::string& tag) {
  std::string pattern = "/tmp/cimarl-ros2-" + tag + "-XXXXXX";
  if (::mkdtemp(pattern.data()) == nullptr) return "";
  return pattern;
}

inline nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

inline std::string to_hex(const std::vector<uint8_t>& bytes) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (uint8_t b : bytes) {
    s += digits[b >> 4];
    s += digits[b & 15];
  }
  return s;
}

inline std::vector<uint8_t> from_hex(const std::string& hex) {
  std::vector<uint8_t> out(hex.size() / 2);
  for (size_t i = 0; i < out.size(); ++i) {
    out[i] = static_cast<uint8_t>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
  }
  return out;
}

}  // namespace cimarl::ros2::testing
