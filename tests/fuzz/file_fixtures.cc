#include "tests/fuzz/file_fixtures.h"

#include "common/config.h"

namespace cimarl::fuzz {

config::ExperimentConfig checkpoint_config(const std::string& algorithm) {
  return parse_config_text("scenario: \"simple_spread\" algorithm: \"" + algorithm +
                               "\" train { batch_size: 4 replay_capacity: 64 }"
                               " network { hidden: 4 layers: 1 }"
                               " curiosity { rnd_hidden: 4 rnd_output: 2 }"
                               " maac { hidden: 4 heads: 2 }",
                           "checkpoint fuzz config");
}

config::ExperimentConfig override_base_config() {
  return parse_config_text(
      "scenario: \"sparse_spread\" algorithm: \"cimaddpg\" seed: 3"
      " train { episodes: 1000 batch_size: 256 gamma: 0.95 }"
      " curiosity { enabled: true beta: 0.5 assignment: UNIFORM }"
      " dds { run_id: \"base\" } env { fidelity: \"planar\" }",
      "override fuzz config");
}

}  // namespace cimarl::fuzz
