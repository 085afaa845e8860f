// `cimarl train` and `cimarl eval` run as a user would: a short run end to end, resume,
// and every kind of bad input refused with a message naming what is wrong.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/files.h"
#include "tests/support/cli_dir_test.h"
#include "tests/support/run_cli.h"

namespace cimarl {
namespace {

using testing::last_line;
using testing::run_cimarl;

using TrainEvalCli = testing::CliDirTest;

const std::string kQuick =
    " --set train.batch_size=64 --set train.warmup_transitions=200 --set "
    "train.checkpoint_every_episodes=10 --set train.log_every_episodes=10 --no-progress";

TEST_F(TrainEvalCli, TrainThenEvalJsonThenResume) {
  const std::string cfg = std::string(CIMARL_SOURCE_DIR) + "/configs/cimaddpg_sparse_spread.pbtxt";
  const std::string run = dir_ + "/run";
  auto r = run_cimarl("train " + cfg + " --episodes 20 --seed 3 --out " + run + kQuick);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("20 episodes"), std::string::npos) << r.output;
  r = run_cimarl("eval " + run + " --episodes 50 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(last_line(r.output));
  for (const char* key : {"scenario", "algorithm", "episodes", "coverage_mean", "coverage_std",
                          "distance_mean", "distance_std"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["scenario"], "sparse_spread");
  EXPECT_EQ(j["algorithm"], "cimaddpg");
  EXPECT_EQ(j["episodes"], 50);
  r = run_cimarl("train --resume " + run + " --episodes 30 --no-progress");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("30 episodes"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(run + "/checkpoints/ckpt-0000000030.pb"));
  // The CSV goes on where it stopped: one header, lines for episodes 10, 20 and 30.
  std::ifstream csv(run + "/metrics.csv");
  std::string line;
  int lines = 0, headers = 0;
  while (std::getline(csv, line)) {
    ++lines;
    headers += line.rfind("episode,", 0) == 0;
  }
  EXPECT_EQ(headers, 1);
  EXPECT_EQ(lines, 4);
}

// `eval --untrained` evaluates the run's initial policy: the same numbers as a run of the same
// seed that never updated (warm-up longer than the run), and not those of the trained one.
TEST_F(TrainEvalCli, UntrainedEvalIsTheRunsInitialPolicy) {
  const std::string cfg = std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_sparse_spread.pbtxt";
  const std::string trained = dir_ + "/trained", idle = dir_ + "/idle";
  auto r = run_cimarl("train " + cfg + " --episodes 40 --seed 5 --out " + trained + kQuick);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_cimarl("train " + cfg + " --episodes 20 --seed 5 --out " + idle + kQuick +
                 " --set train.warmup_transitions=100000");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(" 0 updates"), std::string::npos) << r.output;
  const auto eval_json = [](const std::string& args) {
    const auto res = run_cimarl("eval " + args + " --episodes 40 --json");
    EXPECT_EQ(res.exit_code, 0) << res.output;
    return nlohmann::json::parse(last_line(res.output));
  };
  const auto untrained = eval_json(trained + " --untrained");
  const auto never_updated = eval_json(idle);
  const auto after_training = eval_json(trained);
  EXPECT_EQ(untrained["distance_mean"], never_updated["distance_mean"]);
  EXPECT_EQ(untrained["return_mean"], never_updated["return_mean"]);
  EXPECT_NE(untrained["distance_mean"], after_training["distance_mean"]);
  r = run_cimarl("eval " + trained + " --untrained --episodes 5");
  EXPECT_NE(r.output.find("untrained policy of"), std::string::npos) << r.output;
}

TEST_F(TrainEvalCli, BadConfigsAreRefusedNamingFileFieldAndValue) {
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {"scenario: \"sparse_spred\"\n", "field scenario = 'sparse_spred': unknown scenario"},
      {"train {\n  batch_size: -3\n}\n", "field train.batch_size = -3"},
      {"train {\n  batch_sise: 3\n}\n", "line 2"},
      {"algorithm: \"qmix\"\n", "'qmix'"},
      {"train { gamma: \"high\" }\n", "line 1"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const std::string path = write("bad" + std::to_string(i++) + ".pbtxt", c.text);
    const auto r = run_cimarl("train " + path + " --episodes 1 --no-progress --out " + dir_ + "/x");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(path), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
  }
  auto r = run_cimarl("train " + dir_ + "/missing.pbtxt");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("missing.pbtxt: cannot open"), std::string::npos) << r.output;
  const std::string good = write("good.pbtxt", "scenario: \"simple_spread\"\n");
  r = run_cimarl("train " + good + " --set train.gama=1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("no field 'gama'"), std::string::npos) << r.output;
  r = run_cimarl("train");
  EXPECT_NE(r.exit_code, 0);
}

TEST_F(TrainEvalCli, DamagedCheckpointsAreRefused) {
  const std::string cfg = std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_simple_spread.pbtxt";
  const std::string run = dir_ + "/run";
  ASSERT_EQ(run_cimarl("train " + cfg + " --episodes 10 --out " + run + kQuick).exit_code, 0);
  const std::string ckpt = run + "/checkpoints/ckpt-0000000010.pb";
  const std::string bytes = read_file(ckpt);
  const std::string truncated = write("truncated.pb", bytes.substr(0, bytes.size() / 3));
  auto r = run_cimarl("eval " + truncated);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("truncated"), std::string::npos) << r.output;
  std::string flipped = bytes;
  flipped[bytes.size() - 100] ^= 0x10;
  const std::string corrupted = write("corrupted.pb", flipped);
  r = run_cimarl("eval " + corrupted);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("corrupted"), std::string::npos) << r.output;
  r = run_cimarl("eval " + dir_ + "/nothing_here");
  EXPECT_EQ(r.exit_code, 2);
}

// A run folder is one run's: a new run refuses a folder holding another (it pruned its own
// newest checkpoint, and eval read the other's), --overwrite moves the old run aside, and a
// folder in use by another process (its run.lock held) is refused even to --resume.
TEST_F(TrainEvalCli, ARunFolderIsOneRuns) {
  const std::string src = std::string(CIMARL_SOURCE_DIR) + "/configs/";
  const std::string run = dir_ + "/run";
  auto r =
      run_cimarl("train " + src + "maddpg_simple_spread.pbtxt --episodes 20 --out " + run + kQuick);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_cimarl("train " + src + "cimaddpg_sparse_spread.pbtxt --episodes 10 --out " + run +
                 kQuick);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(run + ": holds another run"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--overwrite"), std::string::npos) << r.output;
  EXPECT_NE(read_file(run + "/config.pbtxt").find("maddpg"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(run + "/checkpoints/ckpt-0000000020.pb"));

  r = run_cimarl("train " + src + "cimaddpg_sparse_spread.pbtxt --episodes 10 --overwrite --out " +
                 run + kQuick);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("moved to " + run + ".old-"), std::string::npos) << r.output;
  EXPECT_NE(read_file(run + "/config.pbtxt").find("cimaddpg"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(run + "/checkpoints/ckpt-0000000020.pb"));
  EXPECT_TRUE(std::filesystem::exists(run + "/checkpoints/ckpt-0000000010.pb"));
  int old_runs = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("run.old-", 0) != 0) continue;
    ++old_runs;
    EXPECT_TRUE(std::filesystem::exists(entry.path() / "checkpoints/ckpt-0000000020.pb"));
  }
  EXPECT_EQ(old_runs, 1);

  // Another writer holds the folder: refused, nothing written.
  const int fd = ::open((run + "/run.lock").c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  r = run_cimarl("train --resume " + run + " --episodes 20 --no-progress");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(run + ": in use by another run"), std::string::npos) << r.output;
  r = run_cimarl("train " + src + "maddpg_simple_spread.pbtxt --overwrite --out " + run + kQuick);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("in use by another run"), std::string::npos) << r.output;
  ::close(fd);
  EXPECT_FALSE(std::filesystem::exists(run + "/checkpoints/ckpt-0000000020.pb"));
  r = run_cimarl("train --resume " + run + " --episodes 20 --no-progress");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

// `train /tmp` ran the built-in defaults: a folder, FIFO or device as CONFIG is refused.
TEST_F(TrainEvalCli, AConfigPathThatIsNotAFileIsRefused) {
  auto r = run_cimarl("train " + dir_ + " --episodes 1 --no-progress --out " + dir_ + "/x");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(dir_ + ": a directory, not a regular file (config file)"),
            std::string::npos)
      << r.output;
  r = run_cimarl("train /dev/zero --episodes 1 --no-progress --out " + dir_ + "/x");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/dev/zero: a device"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/x"));
}

// eval and --resume never read a checkpoint through a link that leaves the run folder.
TEST_F(TrainEvalCli, CheckpointLinksOutOfTheRunAreRefused) {
  const std::string cfg = std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_simple_spread.pbtxt";
  const std::string run = dir_ + "/run", other = dir_ + "/other";
  ASSERT_EQ(run_cimarl("train " + cfg + " --episodes 10 --out " + other + kQuick).exit_code, 0);
  make_dirs(run + "/checkpoints");
  std::filesystem::create_symlink(other + "/checkpoints/ckpt-0000000010.pb",
                                  run + "/checkpoints/ckpt-0000000010.pb");
  auto r = run_cimarl("eval " + run + " --episodes 5");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("leads out of " + run), std::string::npos) << r.output;
  r = run_cimarl("train --resume " + run + " --episodes 20 --no-progress");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("leads out of " + run), std::string::npos) << r.output;
}

TEST_F(TrainEvalCli, EveryCommandHasHelp) {
  for (const char* cmd : {"", "train", "eval", "sim", "sim replay", "demo", "bench", "bench env",
                          "bench update", "bench train", "dds-config"}) {
    const auto r = run_cimarl(std::string(cmd) + " --help");
    EXPECT_EQ(r.exit_code, 0) << cmd << ": " << r.output;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << cmd;
  }
}

}  // namespace
}  // namespace cimarl
