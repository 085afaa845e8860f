// RolloutWorker on envs that end their episodes on different steps: episodes are counted
// and numbered per env, and the state a checkpoint keeps (saved on any step, not only when
// every env ends together) makes a resumed worker draw the same episodes.
#include <gtest/gtest.h>

#include <map>
#include <numeric>
#include <utility>
#include <vector>

#include "actor/rollout.h"
#include "tests/support/varied_length_env.h"

namespace cimarl {
namespace {

using testing::VariedLengthEnv;

constexpr int kEnvs = 5;

sim::EnvOptions options() {
  sim::EnvOptions eo;
  eo.num_envs = kEnvs;
  eo.seed = 21;
  eo.stream_base = 3;
  return eo;
}

std::unique_ptr<RolloutWorker> make_worker() {
  const sim::EnvSpec spec = VariedLengthEnv::test_spec();
  PolicyShape ps{spec.n_agents, spec.obs_dim, spec.act_dim, 16, 1};
  auto worker = std::make_unique<RolloutWorker>(std::make_unique<VariedLengthEnv>(options()), ps,
                                                1.0f, Rng::derive(5, 7));
  Rng init(11);
  worker->policy().init(init);
  return worker;
}

// Per env, the (length, mark) of each episode it finished, in order.
using Drawn = std::map<int, std::vector<std::pair<int, double>>>;

void run_steps(RolloutWorker& worker, int steps, Drawn& drawn, int64_t* ended = nullptr) {
  std::vector<float> rows(static_cast<size_t>(worker.num_envs()) * worker.layout().row_width());
  for (int s = 0; s < steps; ++s) {
    worker.step(rows.data());
    int previous_env = -1;
    for (const EpisodeResult& ep : worker.finished()) {
      EXPECT_GT(ep.env, previous_env) << "finished() in env order";
      previous_env = ep.env;
      // `drawn` holds every episode the env finished so far (the run started fresh).
      EXPECT_EQ(ep.env_episode, static_cast<int64_t>(drawn[ep.env].size()));
      EXPECT_EQ(ep.steps, static_cast<int>(ep.metrics[VariedLengthEnv::kStepsToGoal]));
      drawn[ep.env].emplace_back(ep.steps, ep.metrics[VariedLengthEnv::kCollision]);
      if (ended != nullptr) ++*ended;
    }
  }
}

TEST(RolloutWorkerEpisodes, CountsAndNumbersEpisodesPerEnv) {
  auto worker = make_worker();
  Drawn drawn;
  int64_t ended = 0;
  run_steps(*worker, 60, drawn, &ended);
  const std::vector<int64_t>& counts = worker->env_episodes();
  ASSERT_EQ(counts.size(), static_cast<size_t>(kEnvs));
  EXPECT_EQ(std::accumulate(counts.begin(), counts.end(), int64_t{0}), ended);
  bool counts_differ = false;
  for (int e = 0; e < kEnvs; ++e) {
    SCOPED_TRACE(e);
    EXPECT_EQ(counts[e], static_cast<int64_t>(drawn[e].size()));
    counts_differ = counts_differ || counts[e] != counts[0];
    // Exactly the episodes the env's stream draws, one after the other (after the one the
    // env's constructor drew, which the worker's reset_all() replaces).
    auto expected = VariedLengthEnv::draws(options(), e, static_cast<int>(counts[e]) + 1);
    expected.erase(expected.begin());
    EXPECT_EQ(drawn[e], expected);
  }
  EXPECT_TRUE(counts_differ) << "the test env should end episodes on different steps";
  EXPECT_FALSE(worker->at_episode_boundary());
}

TEST(RolloutWorkerEpisodes, ResumedWorkerDrawsTheSameEpisodes) {
  auto straight = make_worker();
  Drawn before;
  run_steps(*straight, 37, before);
  // Some envs are in the middle of an episode: the state is still a valid resume point.
  ASSERT_FALSE(straight->at_episode_boundary());
  const RolloutResumeState saved = straight->resume_state();
  ASSERT_EQ(saved.env_episodes, straight->env_episodes());
  Drawn after_straight = before;
  run_steps(*straight, 80, after_straight);

  auto resumed = make_worker();
  resumed->resume(saved);
  EXPECT_EQ(resumed->env_episodes(), saved.env_episodes);
  EXPECT_TRUE(resumed->at_episode_boundary());  // every env begins its episode again
  Drawn after_resume;
  std::vector<float> rows(static_cast<size_t>(kEnvs) * resumed->layout().row_width());
  for (int s = 0; s < 80; ++s) {
    resumed->step(rows.data());
    for (const EpisodeResult& ep : resumed->finished()) {
      // Numbering continues from the saved counts.
      EXPECT_EQ(ep.env_episode,
                saved.env_episodes[ep.env] + static_cast<int64_t>(after_resume[ep.env].size()));
      after_resume[ep.env].emplace_back(ep.steps, ep.metrics[VariedLengthEnv::kCollision]);
    }
  }
  for (int e = 0; e < kEnvs; ++e) {
    SCOPED_TRACE(e);
    // Env e's j-th episode is the same episode in both runs (the resumed run is behind by
    // the part of the interrupted episode it steps again, so compare what both reached).
    const size_t first = static_cast<size_t>(saved.env_episodes[e]);
    ASSERT_GE(after_straight[e].size(), first);
    const size_t common = std::min(after_straight[e].size() - first, after_resume[e].size());
    ASSERT_GT(common, 2u);
    for (size_t j = 0; j < common; ++j) {
      EXPECT_EQ(after_resume[e][j], after_straight[e][first + j]) << "episode " << first + j;
    }
  }
}

TEST(RolloutWorkerEpisodes, ResumeRefusesStateOfOtherEnvs) {
  auto worker = make_worker();
  RolloutResumeState state = worker->resume_state();
  state.env_rng.pop_back();
  EXPECT_THROW(worker->resume(state), std::invalid_argument);
  state = worker->resume_state();
  state.env_episodes.push_back(0);
  EXPECT_THROW(worker->resume(state), std::invalid_argument);
}

}  // namespace
}  // namespace cimarl
