// Child processes (common/process.h): where their output goes, what they inherit, how they
// ended, and that a stop ends within its bound even for a child that ignores the signal or is
// stopped.
#include "common/process.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "common/files.h"

namespace cimarl {
namespace {

namespace fs = std::filesystem;

class Process : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("cimarl_process_test_" + std::to_string(::getpid())))
               .string();
    fs::remove_all(dir_);
    make_dirs(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  std::string dir_;
};

// Blocks until `pid` ends; its wait status.
int wait_for(pid_t pid) {
  int status = 0;
  EXPECT_EQ(waitpid(pid, &status, 0), pid);
  return status;
}

std::string file_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Polls (bounded) until `done` holds; the children's own pace decides, not a timing claim.
bool eventually(const std::function<bool()>& done) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

// A shell that ignores SIGTERM and says so in `ready_file` before it waits.
pid_t start_term_ignoring(const std::string& ready_file, const std::string& log) {
  return start_process(
      {"/bin/sh", "-c",
       "trap '' TERM; echo ready > " + ready_file + "; while :; do sleep 0.05; done"},
      {log});
}

TEST_F(Process, StdoutAndStderrGoToOneFileAppended) {
  write_file_atomic(path("log"), "before\n");
  const pid_t pid =
      start_process({"/bin/sh", "-c", "echo out; echo err >&2; echo out2"}, {path("log")});
  const int status = wait_for(pid);
  EXPECT_EQ(describe_exit(status), "exit code 0");
  EXPECT_EQ(file_text(path("log")), "before\nout\nerr\nout2\n");
}

TEST_F(Process, StdoutTruncatedApartFromStderr) {
  write_file_atomic(path("out"), "old result that is long\n");
  write_file_atomic(path("err"), "earlier\n");
  const pid_t pid = start_process({"/bin/sh", "-c", "echo result; echo warning >&2"},
                                  {path("out"), /*truncate_stdout=*/true, path("err")});
  EXPECT_EQ(exit_status(wait_for(pid)), 0);
  EXPECT_EQ(file_text(path("out")), "result\n");
  EXPECT_EQ(file_text(path("err")), "earlier\nwarning\n");
}

TEST_F(Process, ChildHasOnlyTheStandardDescriptorsAndItsOwnGroup) {
  // A descriptor of the parent without close-on-exec (as a DDS socket might be).
  const int fd = open("/dev/null", O_RDONLY);
  ASSERT_GE(fd, 3);
  const std::string fd_text = std::to_string(fd);
  // The shell prints its pid, its process group (field 5 of /proc/self/stat) and whether
  // the parent's descriptor is open in it.
  const pid_t pid =
      start_process({"/bin/sh", "-c",
                     "read -r pid comm state ppid pgrp rest < /proc/$$/stat; echo \"$$ $pgrp\"; "
                     "if [ -e /proc/$$/fd/" +
                         fd_text + " ]; then echo inherited; else echo closed; fi"},
                    {path("log")});
  EXPECT_EQ(exit_status(wait_for(pid)), 0);
  close(fd);
  const std::string text = file_text(path("log"));
  std::istringstream in(text);
  long shell_pid = 0, group = 0;
  std::string inherited;
  in >> shell_pid >> group >> inherited;
  EXPECT_EQ(shell_pid, pid) << text;
  EXPECT_EQ(group, pid) << text;  // its own process group: Ctrl-C reaches only the parent
  EXPECT_EQ(inherited, "closed") << text;
}

TEST_F(Process, ProgramThatCannotRunExits127) {
  const pid_t pid = start_process({path("no_such_program")}, {path("log")});
  EXPECT_EQ(describe_exit(wait_for(pid)), "exit code 127");
}

TEST_F(Process, OutputThatCannotBeOpenedIsRefusedNamingTheFile) {
  const std::string missing = path("no_such_dir/log");
  try {
    start_process({"/bin/true"}, {missing});
    FAIL() << "started";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  // Never written through a link planted in place of the log.
  write_file_atomic(path("victim"), "victim\n");
  fs::create_symlink(path("victim"), path("link.log"));
  EXPECT_THROW(start_process({"/bin/true"}, {path("link.log")}), std::runtime_error);
  EXPECT_EQ(file_text(path("victim")), "victim\n");
  EXPECT_THROW(start_process({}, {path("log")}), std::invalid_argument);
}

TEST_F(Process, PollExitSaysWhetherAChildEnded) {
  const pid_t pid = start_process({"/bin/sh", "-c", "exit 4"}, {path("log")});
  std::optional<int> status;
  ASSERT_TRUE(eventually([&] { return (status = poll_exit(pid)).has_value(); }));
  EXPECT_EQ(describe_exit(*status), "exit code 4");
  EXPECT_EQ(exit_status(*status), 4);
  EXPECT_EQ(poll_exit(pid), -1);  // reaped already: no child of ours any more

  const pid_t running = start_process({"/bin/sleep", "100"}, {path("log")});
  EXPECT_FALSE(poll_exit(running).has_value());
  kill(running, SIGKILL);
  const int killed = wait_for(running);
  EXPECT_EQ(describe_exit(killed), "killed by signal 9");
  EXPECT_EQ(exit_status(killed), 128 + SIGKILL);
}

TEST_F(Process, StopEndsACooperativeChildWithTheSignal) {
  const pid_t pid = start_process({"/bin/sleep", "100"}, {path("log")});
  const std::vector<StoppedProcess> stopped = stop_processes({pid}, SIGTERM, 100);
  ASSERT_EQ(stopped.size(), 1u);
  EXPECT_EQ(stopped[0].pid, pid);
  EXPECT_FALSE(stopped[0].killed);
  EXPECT_EQ(describe_exit(stopped[0].wait_status), "killed by signal 15");
  EXPECT_EQ(kill(pid, 0), -1);  // reaped
}

TEST_F(Process, StopKillsAChildThatIgnoresTheSignalAfterTheGrace) {
  const pid_t stubborn = start_term_ignoring(path("ready"), path("log"));
  const pid_t cooperative = start_process({"/bin/sleep", "100"}, {path("log2")});
  ASSERT_TRUE(eventually([&] { return file_text(path("ready")) == "ready\n"; }));
  const std::vector<StoppedProcess> stopped = stop_processes({stubborn, cooperative}, SIGTERM, 0.3);
  ASSERT_EQ(stopped.size(), 2u);
  EXPECT_TRUE(stopped[0].killed);
  EXPECT_EQ(describe_exit(stopped[0].wait_status), "killed by signal 9");
  EXPECT_FALSE(stopped[1].killed);
  EXPECT_EQ(describe_exit(stopped[1].wait_status), "killed by signal 15");
}

TEST_F(Process, StopKillsAStoppedChild) {
  // SIGSTOP: the SIGTERM stays pending, the child would hold its parent for ever.
  const pid_t pid = start_process({"/bin/sleep", "100"}, {path("log")});
  ASSERT_EQ(kill(pid, SIGSTOP), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, WUNTRACED), pid);
  ASSERT_TRUE(WIFSTOPPED(status));
  const std::vector<StoppedProcess> stopped = stop_processes({pid}, SIGTERM, 0.2);
  EXPECT_TRUE(stopped[0].killed);
  EXPECT_EQ(describe_exit(stopped[0].wait_status), "killed by signal 9");
}

TEST_F(Process, StopIsCutShortWhenAskedWhileWaiting) {
  const pid_t pid = start_term_ignoring(path("ready"), path("log"));
  ASSERT_TRUE(eventually([&] { return file_text(path("ready")) == "ready\n"; }));
  int calls = 0;
  // A grace of an hour, cut short at the first call (a second Ctrl-C).
  const std::vector<StoppedProcess> stopped = stop_processes({pid}, SIGTERM, 3600, [&] {
    ++calls;
    return true;
  });
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(stopped[0].killed);
  EXPECT_EQ(describe_exit(stopped[0].wait_status), "killed by signal 9");
}

TEST_F(Process, RunCommandCollectsOutputAndExitCode) {
  const CommandOutput ok = run_command("sh", {"-c", "echo hello; echo there >&2; exit 3"});
  EXPECT_EQ(ok.exit_code, 3);
  EXPECT_EQ(ok.output, "hello\nthere\n");
  const CommandOutput here = run_command("pwd", {}, dir_);
  EXPECT_EQ(here.output, fs::canonical(dir_).string() + "\n");
  EXPECT_EQ(run_command("cimarl_no_such_program_anywhere", {}).exit_code, 127);
}

TEST_F(Process, SelfExeIsThisProgram) { EXPECT_EQ(fs::path(self_exe()).filename(), "common_test"); }

}  // namespace
}  // namespace cimarl
