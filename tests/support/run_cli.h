// Runs the cimarl program as a user would, for tests of its commands.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace cimarl::testing {

struct RunResult {
  int exit_code;
  std::string output;  // stdout and stderr
};

// Runs a shell command and collects its output (stdout and stderr) and exit status; a command
// killed by a signal (e.g. by `timeout -s KILL`) has exit code -1.
inline RunResult run_shell(const std::string& command) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return {-1, "popen failed"};
  std::string output;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

// Runs `cimarl <args>` (CIMARL_BINARY) and collects its output and exit status.
inline RunResult run_cimarl(const std::string& args) {
  return run_shell(std::string(CIMARL_BINARY) + " " + args);
}

inline std::string last_line(const std::string& text) {
  const size_t end = text.find_last_not_of('\n');
  if (end == std::string::npos) return "";
  const size_t begin = text.rfind('\n', end);
  return text.substr(begin == std::string::npos ? 0 : begin + 1,
                     end - (begin == std::string::npos ? 0 : begin + 1) + 1);
}

}  // namespace cimarl::testing
