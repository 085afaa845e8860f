// The Trainer on turtlebot3_nav (DART, episodes of up to 500 steps that end on different
// steps per env): resume gives the same next updates, and a seed gives the same run under
// rollout.threads 1 and 2. Small networks and batches keep it to a few seconds.
#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "driver/trainer.h"
#include "learner/checkpoint.h"

namespace cimarl {
namespace {

std::string temp_run(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("cimarl_tb3_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d.string();
}

config::ExperimentConfig quick_nav(const std::string& algorithm, int envs) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm(algorithm);
  cfg.set_scenario("turtlebot3_nav");
  cfg.mutable_rollout()->set_envs(envs);
  cfg.mutable_network()->set_hidden(32);
  cfg.mutable_train()->set_batch_size(64);
  cfg.mutable_train()->set_warmup_transitions(256);
  cfg.mutable_train()->set_steps_per_update(25);
  cfg.mutable_train()->set_checkpoint_every_episodes(4);
  cfg.mutable_train()->set_log_every_episodes(2);
  cfg.mutable_curiosity()->set_enabled(algorithm == "cimaddpg");
  return cfg;
}

TrainerOptions files_in(const std::string& dir) {
  TrainerOptions o;
  o.run_dir = dir;
  o.progress = false;
  return o;
}

TrainerOptions no_files() {
  TrainerOptions o;
  o.progress = false;
  o.write_files = false;
  return o;
}

std::string learner_bytes(const Trainer& t) {
  proto::LearnerState s;
  t.algorithm().save(&s);
  return s.SerializeAsString();
}

// One env: every episode end is a boundary of all envs, so a resumed run steps the very
// episodes the uninterrupted run steps, and the next update rounds (after more env steps)
// are equal, parameters and optimiser state included.
TEST(TrainerTurtlebot3, ResumeAtAnEpisodeBoundaryGivesTheSameNextUpdates) {
  for (const std::string algorithm : {"maddpg", "cimaddpg"}) {
    SCOPED_TRACE(algorithm);
    const std::string dir = temp_run("resume_boundary_" + algorithm);
    const auto cfg = quick_nav(algorithm, 1);
    int64_t updates_at_stop = 0, steps_at_stop = 0;
    {
      Trainer first(cfg, files_in(dir));
      first.run(6);
      ASSERT_TRUE(first.worker().at_episode_boundary());
      updates_at_stop = first.algorithm().updates();
      steps_at_stop = first.env_steps();
    }
    ASSERT_GT(updates_at_stop, 0) << "warm-up not over: the test would compare nothing";
    std::string used;
    const proto::Checkpoint ckpt = read_latest_checkpoint(dir, &used);
    EXPECT_EQ(ckpt.episodes(), 6);
    Trainer resumed(ckpt, cfg, files_in(dir));
    EXPECT_EQ(resumed.replay().size(), steps_at_stop);
    resumed.run_until_updates(updates_at_stop + 3);

    Trainer straight(cfg, no_files());
    straight.run_until_updates(updates_at_stop + 3);
    EXPECT_EQ(resumed.env_steps(), straight.env_steps());
    EXPECT_EQ(resumed.episodes(), straight.episodes());
    EXPECT_EQ(resumed.algorithm().policy().block(), straight.algorithm().policy().block());
    EXPECT_EQ(learner_bytes(resumed), learner_bytes(straight));
    std::filesystem::remove_all(dir);
  }
}

// Three envs: the checkpoint is taken with envs in the middle of episodes. The resumed run
// restarts those episodes (same streams, same counts), and with replay and learner restored
// the next update round on the replay as it is equals the original trainer's at that point.
TEST(TrainerTurtlebot3, ResumeMidEpisodeRestoresReplayAndLearnerForTheNextUpdate) {
  const std::string dir = temp_run("resume_mid");
  const auto cfg = quick_nav("cimaddpg", 3);
  Trainer first(cfg, files_in(dir));
  first.run(9);
  ASSERT_FALSE(first.worker().at_episode_boundary()) << "no env mid-episode: nothing tested";
  ASSERT_GT(first.algorithm().updates(), 0);
  std::string used;
  const proto::Checkpoint ckpt = read_latest_checkpoint(dir, &used);
  ASSERT_EQ(ckpt.episodes(), first.episodes());
  Trainer resumed(ckpt, cfg, files_in(dir));
  EXPECT_TRUE(resumed.worker().at_episode_boundary());
  EXPECT_EQ(resumed.worker().env_episodes(), first.worker().env_episodes());
  // The restarted episodes begin from the streams that began the interrupted ones.
  EXPECT_EQ(resumed.worker().resume_state().env_rng, first.worker().resume_state().env_rng);
  EXPECT_EQ(resumed.replay().serialize(), first.replay().serialize());
  EXPECT_EQ(learner_bytes(resumed), learner_bytes(first));
  for (int round = 0; round < 2; ++round) {
    first.update_round();
    resumed.update_round();
    EXPECT_EQ(resumed.algorithm().policy().block(), first.algorithm().policy().block());
  }
  EXPECT_EQ(learner_bytes(resumed), learner_bytes(first));
  std::filesystem::remove_all(dir);
}

TEST(TrainerTurtlebot3, SameSeedSameRunUnderOneAndTwoRolloutThreads) {
  auto cfg = quick_nav("cimaddpg", 4);
  cfg.mutable_rollout()->set_threads(1);
  Trainer one(cfg, no_files());
  one.run(10);
  cfg.mutable_rollout()->set_threads(2);
  Trainer two(cfg, no_files());
  two.run(10);
  ASSERT_GT(one.algorithm().updates(), 0);
  EXPECT_EQ(one.env_steps(), two.env_steps());
  EXPECT_EQ(one.episodes(), two.episodes());
  EXPECT_EQ(one.algorithm().updates(), two.algorithm().updates());
  EXPECT_EQ(one.replay().serialize(), two.replay().serialize());
  EXPECT_EQ(learner_bytes(one), learner_bytes(two));
  cfg.set_seed(2);
  Trainer other(cfg, no_files());
  other.run(10);
  EXPECT_NE(other.replay().serialize(), one.replay().serialize());
}

}  // namespace
}  // namespace cimarl
