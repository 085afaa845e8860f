#include "cli/report/run_evaluation.h"

#include <stdexcept>

#include "cli/render/draw.h"
#include "cli/render/episode_trace.h"
#include "common/config.h"
#include "learner/algorithm.h"
#include "learner/checkpoint.h"

namespace cimarl::report {
namespace {

void replace_all(std::string* text, const std::string& from, const std::string& to) {
  for (size_t at = text->find(from); at != std::string::npos; at = text->find(from, at)) {
    text->replace(at, from.size(), to);
    at += to.size();
  }
}

}  // namespace

std::string inline_svg(const std::string& document, const std::string& prefix) {
  const size_t start = document.find("<svg");
  if (start == std::string::npos) throw std::runtime_error("cairo SVG output without <svg");
  std::string svg = document.substr(start);
  replace_all(&svg, " id=\"", " id=\"" + prefix);
  replace_all(&svg, "href=\"#", "href=\"#" + prefix);
  replace_all(&svg, "url(#", "url(#" + prefix);
  return svg;
}

RunEvaluation evaluate_run(const std::string& run_dir, const EvaluationOptions& options) {
  if (options.episodes < 0 || options.render_episodes < 0) {
    throw std::invalid_argument("--eval-episodes and --render-episodes must be >= 0, got " +
                                std::to_string(options.episodes) + " and " +
                                std::to_string(options.render_episodes));
  }
  RunEvaluation out;
  const proto::Checkpoint ckpt = read_latest_checkpoint(run_dir, &out.checkpoint);
  out.trained_episodes = ckpt.episodes();
  out.seed = options.seed;
  const config::ExperimentConfig cfg =
      parse_config_text(ckpt.config_text(), out.checkpoint + " (embedded config)");
  const sim::EnvSpec spec = sim::scenario_spec(cfg);  // shapes only: no world is built
  auto algorithm = make_algorithm(cfg, TransitionLayout{spec.n_agents, spec.obs_dim, spec.act_dim});
  algorithm->load(ckpt.learner());
  if (options.episodes > 0) {
    out.result = evaluate(cfg, algorithm->policy().block(), options.episodes, options.seed);
    out.evaluated = true;
  }
  if (options.render_episodes > 0) {
    render::DrawOptions draw;
    draw.width = options.render_width;
    for (const render::EpisodeTrace& t : render::record_episodes(
             cfg, algorithm->policy().block(), options.render_episodes, options.seed)) {
      out.episode_svgs.push_back(
          inline_svg(render::svg_text(t, draw), "episode" + std::to_string(t.episode) + "-"));
    }
  }
  return out;
}

}  // namespace cimarl::report
