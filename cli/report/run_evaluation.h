// The report's own evaluation of a run's latest checkpoint: `cimarl eval`'s protocol
// (learner/evaluate.h, exploration off) and a few episodes drawn by `cimarl render`'s code
// (cli/render/), kept as SVG text for the page.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "learner/evaluate.h"

namespace cimarl::report {

struct EvaluationOptions {
  int episodes = 100;       // test episodes; 0: no evaluation
  int render_episodes = 2;  // episodes drawn; 0: none
  uint64_t seed = 12345;    // `cimarl eval`'s default: the same episodes
  int render_width = 800;   // points (as cimarl render; the page shows them smaller)
};

struct RunEvaluation {
  std::string checkpoint;  // the file used
  int64_t trained_episodes = 0;
  bool evaluated = false;  // result is set
  EvalResult result;
  uint64_t seed = 0;
  std::vector<std::string> episode_svgs;  // <svg ...>...</svg>, ids unique on the page
};

// Evaluates and draws the latest good checkpoint of `run_dir`; throws (naming the file)
// when there is none or it cannot be read, std::invalid_argument for negative counts.
RunEvaluation evaluate_run(const std::string& run_dir, const EvaluationOptions& options);

// cairo's SVG document made fit to sit inside HTML: the XML prolog dropped and every id
// (and each reference to one) prefixed with `prefix`, so that several drawings on one page
// do not share glyph and clip ids.
std::string inline_svg(const std::string& document, const std::string& prefix);

}  // namespace cimarl::report
