// `cimarl render` and its library: episodes recorded through VectorEnv::scene and drawn as
// SVG and PNG files, from a trained particle run and an untrained TurtleBot3 policy; bad
// arguments refused.
#include <unistd.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "cli/render/draw.h"
#include "cli/render/episode_trace.h"
#include "common/files.h"
#include "nn/policy.h"
#include "tests/support/cli_dir_test.h"
#include "tests/support/run_cli.h"

namespace cimarl {
namespace {

using testing::run_cimarl;

using Render = testing::CliDirTest;

bool is_png(const std::string& path) { return read_file(path).rfind("\x89PNG\r\n\x1a\n", 0) == 0; }

bool is_svg(const std::string& path) {
  const std::string text = read_file(path);
  return text.rfind("<?xml", 0) == 0 && text.find("<svg") != std::string::npos &&
         text.find("</svg>") != std::string::npos;
}

int files_in(const std::string& dir) {
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) n += entry.is_regular_file();
  return n;
}

// A fresh (untrained) policy for cfg's scenario.
nn::Params untrained_policy(const config::ExperimentConfig& cfg) {
  const sim::EnvSpec spec = sim::scenario_spec(cfg);
  PolicySet policy(PolicyShape{spec.n_agents, spec.obs_dim, spec.act_dim, cfg.network().hidden(),
                               cfg.network().layers()},
                   1);
  Rng rng(11);
  policy.init(rng);
  return policy.block();
}

TEST_F(Render, UntrainedTurtlebotEpisodeIsRecordedAndDrawn) {
  config::ExperimentConfig cfg;
  cfg.set_scenario("turtlebot3_nav");
  cfg.set_algorithm("maddpg");
  const auto traces = render::record_episodes(cfg, untrained_policy(cfg), 1, 4);
  ASSERT_EQ(traces.size(), 1u);
  const render::EpisodeTrace& t = traces[0];
  EXPECT_EQ(t.scenario, "turtlebot3_nav");
  EXPECT_GT(t.steps, 0);
  EXPECT_LE(t.steps, 500);
  ASSERT_EQ(t.paths.size(), 3u);
  for (const auto& path : t.paths) EXPECT_EQ(path.size(), static_cast<size_t>(t.steps) + 1);
  ASSERT_EQ(t.last.agents.size(), 3u);
  for (const auto& a : t.last.agents) EXPECT_EQ(a.ray_ends.size(), 24u);
  EXPECT_EQ(t.metrics.size(), t.metric_names.size());
  EXPECT_EQ(t.last.step, t.steps);
  render::write_svg(t, dir_ + "/tb.svg");
  render::write_png(t, dir_ + "/tb.png");
  EXPECT_TRUE(is_svg(dir_ + "/tb.svg"));
  EXPECT_TRUE(is_png(dir_ + "/tb.png"));
}

TEST_F(Render, TargetAreasAreDrawnForSparseDomain) {
  config::ExperimentConfig cfg;
  cfg.set_scenario("sparse_domain");
  cfg.set_algorithm("maac");  // categorical actions
  const auto traces = render::record_episodes(cfg, untrained_policy(cfg), 2, 4);
  ASSERT_EQ(traces.size(), 2u);
  EXPECT_EQ(traces[1].episode, 1);
  EXPECT_EQ(traces[1].steps, 45);
  EXPECT_EQ(traces[1].first.targets[0].kind, sim::SceneTarget::Kind::kArea);
  render::write_png(traces[1], dir_ + "/d.png");
  EXPECT_TRUE(is_png(dir_ + "/d.png"));
  EXPECT_THROW(render::record_episodes(cfg, untrained_policy(cfg), 0, 4), std::invalid_argument);
  EXPECT_THROW(render::write_png(traces[0], dir_ + "/no/such/dir/d.png"), std::runtime_error);
}

TEST_F(Render, CliDrawsEpisodesOfATrainedParticleRun) {
  const std::string cfg = std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_simple_spread.pbtxt";
  const std::string run = dir_ + "/run";
  auto r = run_cimarl("train " + cfg + " --episodes 10 --seed 2 --out " + run +
                      " --set train.batch_size=64 --set train.warmup_transitions=100"
                      " --set train.checkpoint_every_episodes=10 --no-progress");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string out = dir_ + "/pictures";
  r = run_cimarl("render " + run + " --episodes 3 --seed 9 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(files_in(out), 6);
  for (int k = 0; k < 3; ++k) {
    const std::string stem = out + "/episode_" + std::to_string(k);
    EXPECT_TRUE(is_svg(stem + ".svg")) << stem;
    EXPECT_TRUE(is_png(stem + ".png")) << stem;
    EXPECT_NE(r.output.find("wrote " + stem + ".svg"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("wrote " + stem + ".png"), std::string::npos) << r.output;
  }
  EXPECT_NE(r.output.find("rendered 3 episodes of simple_spread"), std::string::npos) << r.output;
}

TEST_F(Render, BadArgumentsAreRefused) {
  auto r = run_cimarl("render " + dir_ + " --episodes 0 --out " + dir_ + "/x");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--episodes: 0 is not allowed, must be >= 1"), std::string::npos)
      << r.output;
  r = run_cimarl("render " + dir_ + " --episodes 2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--out DIR is required"), std::string::npos) << r.output;
  r = run_cimarl("render " + dir_ + "/nothing_here --out " + dir_ + "/x");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/x"));
  r = run_cimarl("render --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--episodes"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace cimarl
