// `cimarl replay|learner|worker --out DIR`: one process per role and folder. With another
// holder of the role's lock (this test), the role refuses to start, naming the folder and the
// holder, before it creates a DDS participant or touches the folder's files.
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "common/run_folder.h"
#include "tests/support/cli_dir_test.h"
#include "tests/support/run_cli.h"

namespace cimarl {
namespace {

using RoleFolderCli = testing::CliDirTest;

// Runs `cimarl ARGS` bounded in time (a role that did start would run until stopped).
testing::RunResult run_bounded(const std::string& args) {
  return testing::run_shell("timeout -s KILL 60 " + std::string(CIMARL_BINARY) + " " + args);
}

TEST_F(RoleFolderCli, ASecondWriterOfARoleIsRefusedNamingTheHolder) {
  const std::string config = std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_simple_spread.pbtxt";
  const std::string run = dir_ + "/run";
  struct Case {
    std::string role, lock, args;
  };
  for (const Case& c : {Case{"replay", "replay", "replay"}, Case{"learner", "learner", "learner"},
                        Case{"worker 3", "worker3", "worker --worker-id 3"}}) {
    SCOPED_TRACE(c.role);
    const RoleLock held(run, c.lock);
    const auto r =
        run_bounded(c.args + " " + config + " --out " + run + " --domain 231 --run-id rolelock");
    EXPECT_NE(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(run + ": in use by another " + c.lock + " (process " +
                            std::to_string(::getpid()) + " holds " + run + "/" + c.lock + ".lock)"),
              std::string::npos)
        << r.output;
    EXPECT_EQ(r.output.find(" of run "), std::string::npos) << r.output;  // no participant
  }
  EXPECT_FALSE(std::filesystem::exists(run + "/checkpoints"));
  EXPECT_FALSE(std::filesystem::exists(run + "/replay_service.snapshot"));
}

}  // namespace
}  // namespace cimarl
