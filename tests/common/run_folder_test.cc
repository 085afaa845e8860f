// A run folder is one run's: a claim locks it, a new run refuses one that holds files, and
// --overwrite moves the old run aside.
#include "common/run_folder.h"

#include <unistd.h>

#include <filesystem>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "common/files.h"

namespace cimarl {
namespace {

namespace fs = std::filesystem;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

class RunFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ =
        (fs::temp_directory_path() / ("cimarl_run_folder_" + std::to_string(::getpid()))).string();
    fs::remove_all(base_);
    make_dirs(base_);
    run_ = base_ + "/run";
  }
  void TearDown() override { fs::remove_all(base_); }
  std::string base_, run_;
};

TEST_F(RunFolder, ANewRunCreatesTheFolderAndLocksIt) {
  const RunFolderClaim claim(run_, RunFolderUse::kNew);
  EXPECT_TRUE(fs::is_directory(run_));
  EXPECT_EQ(read_file(run_lock_path(run_)), std::to_string(::getpid()) + "\n");
  // A second writer (another open of the lock: flock conflicts even in one process).
  for (const RunFolderUse use :
       {RunFolderUse::kNew, RunFolderUse::kContinue, RunFolderUse::kOverwrite}) {
    const std::string msg = error_of([&] { RunFolderClaim again(run_, use); });
    EXPECT_NE(msg.find(run_ + ": in use by another run (process " + std::to_string(::getpid())),
              std::string::npos)
        << msg;
  }
  EXPECT_TRUE(fs::is_directory(run_));  // --overwrite never moves a live run
}

// A role writing a run folder (`cimarl replay --out DIR`) holds <dir>/<role>.lock: a second
// one of the same role is refused naming the holder, other roles and launch's run claim share
// the folder, the lock goes with its holder, and a role's lock makes no folder "hold files".
TEST_F(RunFolder, OneWriterPerRoleAndFolder) {
  {
    const RoleLock replay(run_, "replay");
    EXPECT_EQ(read_file(run_ + "/replay.lock"), std::to_string(::getpid()) + "\n");
    const std::string msg = error_of([&] { RoleLock again(run_, "replay"); });
    EXPECT_NE(msg.find(run_ + ": in use by another replay (process " + std::to_string(::getpid()) +
                       " holds " + run_ + "/replay.lock)"),
              std::string::npos)
        << msg;
    const RoleLock learner(run_, "learner");
    const RoleLock worker0(run_, "worker0");
    const RoleLock worker1(run_, "worker1");
    EXPECT_NE(
        error_of([&] { RoleLock again(run_, "worker1"); }).find(": in use by another worker1"),
        std::string::npos);
    // Launch's claim of a new run: the role locks are not another run's files.
    const RunFolderClaim claim(run_, RunFolderUse::kNew);
  }
  const RoleLock after(run_, "replay");  // released with the first holder
  write_file_atomic(base_ + "/file", "x");
  EXPECT_NE(
      error_of([&] { RoleLock in_file(base_ + "/file", "learner"); }).find("is not a directory"),
      std::string::npos);
}

TEST_F(RunFolder, ANewRunRefusesAFolderHoldingFiles) {
  make_dirs(run_ + "/checkpoints");
  write_file_atomic(run_ + "/config.pbtxt", "algorithm: \"maddpg\"\n");
  const std::string msg = error_of([&] { RunFolderClaim claim(run_, RunFolderUse::kNew); });
  EXPECT_NE(msg.find(run_ + ": holds another run (checkpoints, config.pbtxt"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("--resume " + run_), std::string::npos) << msg;
  EXPECT_NE(msg.find("--overwrite"), std::string::npos) << msg;
  EXPECT_NO_THROW(RunFolderClaim(run_, RunFolderUse::kContinue));
  // A folder with only a lock left behind (a run that stopped) is empty.
  fs::remove_all(run_ + "/checkpoints");
  fs::remove(run_ + "/config.pbtxt");
  EXPECT_NO_THROW(RunFolderClaim(run_, RunFolderUse::kNew));
}

TEST_F(RunFolder, OverwriteMovesTheOldRunAside) {
  make_dirs(run_);
  write_file_atomic(run_ + "/metrics.csv", "episode\n1\n");
  std::string moved;
  {
    const RunFolderClaim claim(run_, RunFolderUse::kOverwrite);
    moved = claim.moved_to();
    EXPECT_EQ(moved.rfind(run_ + ".old-", 0), 0u) << moved;
    EXPECT_FALSE(fs::exists(run_ + "/metrics.csv"));
  }
  EXPECT_EQ(read_file(moved + "/metrics.csv"), "episode\n1\n");
  // Twice in the same second: another name.
  write_file_atomic(run_ + "/metrics.csv", "episode\n2\n");
  const RunFolderClaim again(run_, RunFolderUse::kOverwrite);
  EXPECT_NE(again.moved_to(), moved);
  EXPECT_EQ(read_file(again.moved_to() + "/metrics.csv"), "episode\n2\n");
}

TEST_F(RunFolder, AFileWhereTheFolderShouldBeIsRefused) {
  write_file_atomic(run_, "x");
  EXPECT_NE(error_of([&] {
              RunFolderClaim claim(run_, RunFolderUse::kNew);
            }).find(run_ + ": exists and is not a directory"),
            std::string::npos);
}

}  // namespace
}  // namespace cimarl
