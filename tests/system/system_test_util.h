// Shared by the system tests: a domain id per test (claimed for this process, see
// tests/support/test_domains.h), run ids, polling with deadlines, status.jsonl.
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <csignal>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/support/test_domains.h"

namespace cimarl::system_testing {

// Each test passes its own index; the same index gives the same domain within a process.
inline int test_domain(int index) { return test_support::test_domain(index); }

inline std::string test_run_id(const std::string& name) {
  return "system-" + name + "-" + std::to_string(::getpid());
}

inline std::string temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("cimarl_system_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

// Polls `done` every 20 ms until it holds or `timeout` passes; returns whether it held.
inline bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

// The last complete line of a JSON-lines file, or null.
inline nlohmann::json last_json_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '}') last = line;
  }
  if (last.empty()) return nullptr;
  try {
    return nlohmann::json::parse(last);
  } catch (const std::exception&) {
    return nullptr;
  }
}

// A child process (e.g. `cimarl launch`) with its output in a file; SIGKILLed if still running
// when destroyed (launch's children die with it: PR_SET_PDEATHSIG).
class LaunchProcess {
 public:
  LaunchProcess(const std::vector<std::string>& args, const std::string& stdout_path) {
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = open(stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      std::vector<char*> argv;
      argv.reserve(args.size());

      argv.reserve(args.size());

      argv.reserve(args.size());

      argv.reserve(args.size());

      argv.reserve(args.size());

      argv.reserve(args.size());

      argv.reserve(args.size());

      argv.reserve(args.size());

      argv.reserve(args.size());

      argv.reserve(args.size());

      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~LaunchProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  LaunchProcess(const LaunchProcess&) = delete;
  LaunchProcess& operator=(const LaunchProcess&) = delete;
  // Exit status, or -1 if it did not exit within `timeout`.
  int wait_exit(std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return -1;
  }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
};

// The argv of a test's `cimarl launch` of configs/maddpg_simple_spread.pbtxt: `workers` workers
// into `out` on `domain`, at most 8 participants, no progress line, 5 s grace; then `extra`.
inline std::vector<std::string> launch_argv(const std::string& out, int domain, int workers,
                                            const std::vector<std::string>& extra) {
  std::vector<std::string> args = {
      CIMARL_BINARY,
      "launch",
      std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_simple_spread.pbtxt",
      "--workers",
      std::to_string(workers),
      "--out",
      out,
      "--domain",
      std::to_string(domain),
      "--max-participants",
      "8",
      "--no-progress",
      "--grace",
      "5"};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

inline nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception&) {
    return nullptr;
  }
}

}  // namespace cimarl::system_testing
