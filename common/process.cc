#include "common/process.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace cimarl {
namespace {

std::vector<char*> c_argv(const std::string& program, const std::vector<std::string>& args) {
  std::vector<char*> v;
  v.push_back(const_cast<char*>(program.c_str()));
  for (const auto& a : args) v.push_back(const_cast<char*>(a.c_str()));
  v.push_back(nullptr);
  return v;
}

// An output file of a child, opened in the parent (close-on-exec there: no other child
// started meanwhile inherits it).
int open_output(const std::string& path, bool truncate) {
  const int fd =
      open(path.c_str(),
           O_WRONLY | O_CREAT | O_NOFOLLOW | O_CLOEXEC | (truncate ? O_TRUNC : O_APPEND), 0644);
  if (fd < 0) {
    throw std::runtime_error(path + ": cannot open a child's output: " + std::strerror(errno));
  }
  return fd;
}

}  // namespace

std::string self_exe() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) {
    throw std::runtime_error("cannot read /proc/self/exe: " + std::string(strerror(errno)));
  }
  return std::string(buf, static_cast<size_t>(n));
}

pid_t start_process(const std::vector<std::string>& argv, const ProcessOutput& output) {
  if (argv.empty()) throw std::invalid_argument("start_process: empty argv");
  if (output.stdout_path.empty()) throw std::invalid_argument("start_process: no stdout_path");
  const std::vector<std::string> args(argv.begin() + 1, argv.end());
  std::vector<char*> cargv = c_argv(argv[0], args);
  const int out_fd = open_output(output.stdout_path, output.truncate_stdout);
  int err_fd = out_fd;
  if (!output.stderr_path.empty()) {
    try {
      err_fd = open_output(output.stderr_path, false);
    } catch (...) {
      close(out_fd);
      throw;
    }
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid == 0) {
    // Die with the parent (and not start at all if it is gone already), own process group.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(1);
    setpgid(0, 0);
    dup2(out_fd, STDOUT_FILENO);  // the copies are not close-on-exec
    dup2(err_fd, STDERR_FILENO);
    close_range(3, ~0U, 0);
    execv(cargv[0], cargv.data());
    _exit(127);
  }
  const int fork_errno = errno;
  close(out_fd);
  if (err_fd != out_fd) close(err_fd);
  if (pid < 0) {
    throw std::runtime_error("fork failed for " + argv[0] + ": " + std::strerror(fork_errno));
  }
  return pid;
}

std::optional<int> poll_exit(pid_t pid) {
  int status = 0;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return status;
    if (r == 0) return std::nullopt;
    if (errno != EINTR) return -1;
  }
}

std::string describe_exit(int wait_status) {
  if (wait_status != -1 && WIFSIGNALED(wait_status)) {
    return "killed by signal " + std::to_string(WTERMSIG(wait_status));
  }
  if (wait_status != -1 && WIFEXITED(wait_status)) {
    return "exit code " + std::to_string(WEXITSTATUS(wait_status));
  }
  return "unknown wait status " + std::to_string(wait_status);
}

int exit_status(int wait_status) {
  if (WIFEXITED(wait_status)) return WEXITSTATUS(wait_status);
  if (WIFSIGNALED(wait_status)) return 128 + WTERMSIG(wait_status);
  return -1;
}

std::vector<StoppedProcess> stop_processes(const std::vector<pid_t>& pids, int sig, double grace_s,
                                           const std::function<bool()>& while_waiting) {
  std::vector<StoppedProcess> out(pids.size());
  std::vector<size_t> running;
  for (size_t i = 0; i < pids.size(); ++i) {
    out[i].pid = pids[i];
    if (const auto ended = poll_exit(pids[i])) {
      out[i].wait_status = *ended;
    } else {
      kill(pids[i], sig);
      running.push_back(i);
    }
  }
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(std::max(0.0, grace_s)));
  while (!running.empty() && Clock::now() < deadline) {
    if (while_waiting && while_waiting()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::vector<size_t> still;
    for (const size_t i : running) {
      if (const auto ended = poll_exit(pids[i])) {
        out[i].wait_status = *ended;
      } else {
        still.push_back(i);
      }
    }
    running.swap(still);
  }
  for (const size_t i : running) {
    kill(pids[i], SIGKILL);
    int status = 0;
    while (waitpid(pids[i], &status, 0) < 0 && errno == EINTR) {
    }
    out[i].wait_status = status;
    out[i].killed = true;
  }
  return out;
}

CommandOutput run_command(const std::string& program, const std::vector<std::string>& args,
                          const std::string& cwd) {
  CommandOutput out;
  int fds[2];
  if (pipe(fds) != 0) return out;
  std::vector<char*> argv = c_argv(program, args);
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return out;
  }
  if (pid == 0) {
    close(fds[0]);
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    close(fds[1]);
    const int null_fd = open("/dev/null", O_RDONLY);
    if (null_fd >= 0) dup2(null_fd, STDIN_FILENO);
    if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(126);
    execvp(program.c_str(), argv.data());
    _exit(127);
  }
  close(fds[1]);
  char buf[4096];
  ssize_t n;
  while ((n = read(fds[0], buf, sizeof buf)) > 0 || (n < 0 && errno == EINTR)) {
    if (n > 0) out.output.append(buf, static_cast<size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  out.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

}  // namespace cimarl
