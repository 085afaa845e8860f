// `cimarl render`: test episodes of a checkpoint drawn as SVG and PNG files (cli/render/).
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "cli/commands.h"
#include "cli/flag_checks.h"
#include "cli/render/draw.h"
#include "cli/render/episode_trace.h"
#include "common/config.h"
#include "common/files.h"
#include "learner/algorithm.h"
#include "learner/checkpoint.h"

namespace cimarl::cli {
namespace {

struct RenderArgs {
  std::string checkpoint;
  std::string out;
  int episodes = 3;
  int64_t seed = 12345;  // eval's default: episode k is eval's episode k
  int width = 800;
};

void run_render(const RenderArgs& a, CommandContext& ctx) {
  if (a.episodes < 1) {
    throw std::invalid_argument("--episodes must be >= 1, got " + std::to_string(a.episodes));
  }
  if (a.out.empty()) throw std::invalid_argument("--out DIR is required");
  if (a.width < 100) {
    throw std::invalid_argument("--width must be >= 100, got " + std::to_string(a.width));
  }
  std::string used;
  const proto::Checkpoint ckpt = read_checkpoint_or_run(a.checkpoint, &used);
  const config::ExperimentConfig cfg =
      parse_config_text(ckpt.config_text(), used + " (embedded config)");
  const sim::EnvSpec spec = sim::scenario_spec(cfg);  // shapes only: no world is built
  auto algorithm = make_algorithm(cfg, TransitionLayout{spec.n_agents, spec.obs_dim, spec.act_dim});
  algorithm->load(ckpt.learner());
  const auto traces = render::record_episodes(cfg, algorithm->policy().block(), a.episodes,
                                              static_cast<uint64_t>(a.seed));
  make_dirs(a.out);
  render::DrawOptions options;
  options.width = a.width;
  for (const render::EpisodeTrace& t : traces) {
    const std::string stem = a.out + "/episode_" + std::to_string(t.episode);
    render::write_svg(t, stem + ".svg", options);
    std::printf("wrote %s.svg\n", stem.c_str());
    render::write_png(t, stem + ".png", options);
    std::printf("wrote %s.png\n", stem.c_str());
  }
  std::printf(
      "rendered %d episodes of %s (%s, checkpoint %s, %lld training episodes; seed %lld, "
      "no exploration) into %s: %zu files\n",
      a.episodes, cfg.scenario().c_str(), cfg.algorithm().c_str(), used.c_str(),
      static_cast<long long>(ckpt.episodes()), static_cast<long long>(a.seed), a.out.c_str(),
      2 * traces.size());
  ctx.exit_code = 0;
}

}  // namespace

void register_render_commands(CLI::App& app, CommandContext& ctx) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* render = app.add_subcommand(
      "render", "Draw test episodes of a checkpoint (exploration off) as SVG and PNG files");
  render
      ->add_option("checkpoint", args->checkpoint,
                   "Checkpoint file, or a run directory (its latest checkpoint)")
      ->required();
  render->add_option("--out", args->out, "Directory for episode_<k>.svg and episode_<k>.png");
  render->add_option("--episodes", args->episodes, "Episodes to draw")
      ->capture_default_str()
      ->check(at_least(1));
  render->add_option("--seed", args->seed, "Seed of the test episodes (as cimarl eval's)")
      ->capture_default_str()
      ->check(at_least(0));
  render->add_option("--width", args->width, "Image width in pixels")
      ->capture_default_str()
      ->check(at_least(100));
  render->callback([args, &ctx] { run_render(*args, ctx); });
}

}  // namespace cimarl::cli
