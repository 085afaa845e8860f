// Child processes of `cimarl experiment`: the cimarl binary itself for training and
// evaluation, gnuplot and git for the results.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace cimarl::experiment {

// This program's path (/proc/self/exe), so children run the same build.
std::string self_exe();

// Starts `program args...` in its own process group (a terminal's Ctrl-C reaches only the
// parent, which stops children itself), killed if the parent dies; stdout to `stdout_path`
// (truncated, or appended to with `append_stdout`) and stderr appended to `stderr_path`.
// Throws std::runtime_error on failure.
pid_t spawn_child(const std::string& program, const std::vector<std::string>& args,
                  const std::string& stdout_path, const std::string& stderr_path,
                  bool append_stdout = false);

struct CommandOutput {
  int exit_code = -1;  // 127: not found; -1: killed by a signal or could not start
  std::string output;  // stdout and stderr
};

// Runs `program args...` (looked up in PATH) in `cwd` (empty: here) and waits for it.
CommandOutput run_command(const std::string& program, const std::vector<std::string>& args,
                          const std::string& cwd = "");

// Exit status as a shell reports it: the exit code, or 128 + signal.
int exit_status(int wait_status);

}  // namespace cimarl::experiment
