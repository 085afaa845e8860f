// Child processes: this program again (/proc/self/exe) or another one, started in a process
// group of its own and killed with its parent; how they ended; stopping them within a bound.
// Used by `cimarl launch` (distributed/supervisor.h) and `cimarl experiment`
// (cli/experiment/runner.cc), which supervise children in their own ways.
#pragma once

#include <sys/types.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cimarl {

// This program's path (/proc/self/exe), so children run the same build. Throws
// std::runtime_error if it cannot be read.
std::string self_exe();

// Where a started process writes. The files are opened by the parent (O_APPEND unless
// truncated, never through a symbolic link, 0644 less the umask), so an error names the file.
struct ProcessOutput {
  std::string stdout_path;       // required
  bool truncate_stdout = false;  // else appended to
  std::string stderr_path;       // empty: the same file as stdout, through one descriptor
};

// Starts argv[0] (a path: not looked up in PATH) with `argv` in a process group of its own (a
// terminal's Ctrl-C reaches only the parent, which stops its children itself), killed
// (SIGKILL) if the parent dies, with only stdin, stdout and stderr open (nothing of the
// parent's, such as its DDS sockets, reaches it). A program that cannot be executed exits
// 127. Throws std::invalid_argument for an empty argv and std::runtime_error naming the file
// that cannot be opened, or when fork fails.
pid_t start_process(const std::vector<std::string>& argv, const ProcessOutput& output);

// The wait status of child `pid` if it has ended (it is reaped), nullopt while it runs; never
// blocks. A pid that is no child of this process (already reaped) counts as ended with -1.
std::optional<int> poll_exit(pid_t pid);

// How a process ended, from its wait status: "exit code 1", "killed by signal 9".
std::string describe_exit(int wait_status);
// The same as a shell reports it: the exit code, or 128 + the signal; -1 otherwise.
int exit_status(int wait_status);

// One child stopped by stop_processes.
struct StoppedProcess {
  pid_t pid = -1;
  int wait_status = -1;
  bool killed = false;  // still running after the grace period (or when cut short): SIGKILLed
};

// Stops children: `sig` to each, then SIGKILL to those still running `grace_s` later, every
// one reaped, so a child that ignores `sig` (or is stopped, SIGSTOP) cannot hold its parent.
// `while_waiting` is called about every 20 ms while they have not all ended; when it returns
// true the grace period ends at once. Returns one entry per pid, in order.
std::vector<StoppedProcess> stop_processes(const std::vector<pid_t>& pids, int sig, double grace_s,
                                           const std::function<bool()>& while_waiting = {});

struct CommandOutput {
  int exit_code = -1;  // 127: not found; -1: killed by a signal or could not start
  std::string output;  // stdout and stderr
};

// Runs `program args...` (looked up in PATH) in `cwd` (empty: here), stdin /dev/null, and
// waits for it.
CommandOutput run_command(const std::string& program, const std::vector<std::string>& args,
                          const std::string& cwd = "");

}  // namespace cimarl
