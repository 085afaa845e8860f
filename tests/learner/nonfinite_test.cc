// A learning rate that blows the networks up (train.actor_lr=1e30): every algorithm counts
// the steps that met non-finite values per network, skips them, keeps finite weights, logs
// the first of each network once; a checkpoint holding NaN is refused naming the network.
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>

#include "learner/algorithm.h"
#include "learner/state_io.h"
#include "tests/support/transition_rows.h"

namespace cimarl {
namespace {

const TransitionLayout kLayout{3, 18, 5};

config::ExperimentConfig cfg_for(const std::string& algorithm) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm(algorithm);
  cfg.set_scenario("simple_spread");
  cfg.mutable_train()->set_batch_size(32);
  cfg.mutable_train()->set_threads(1);
  return cfg;
}

std::vector<float> batch(int size, Rng& rng) {
  std::vector<float> rows(static_cast<size_t>(size) * kLayout.row_width());
  for (int b = 0; b < size; ++b) {
    float* r = rows.data() + static_cast<size_t>(b) * kLayout.row_width();
    for (int k = 0; k < kLayout.row_width(); ++k) r[k] = static_cast<float>(rng.uniform(-1, 1));
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 5; ++k) r[kLayout.act_offset(j) + k] = 0.2f;  // actions in [0, 1]
    }
    r[kLayout.terminal_offset()] = 0.0f;
  }
  test_support::clear_agent_flags(kLayout, rows.data(), static_cast<size_t>(size));
  return rows;
}

void run_rounds(Algorithm& algo, int rounds, Rng& rng) {
  for (int round = 0; round < rounds; ++round) {
    std::vector<std::vector<float>> b;
    std::vector<const float*> p;
    b.reserve(algo.batches_per_round());

    for (int k = 0; k < algo.batches_per_round(); ++k) b.push_back(batch(algo.batch_size(), rng));
    p.reserve(b.size());

    for (auto& x : b) p.push_back(x.data());
    algo.update_round(p.data());
  }
}

double metric(const Algorithm& algo, const std::string& name) {
  for (const Metric& m : algo.metrics()) {
    if (m.name == name) return m.value;
  }
  ADD_FAILURE() << "no metric " << name;
  return -1;
}

// Every parameter and optimiser moment of every network of the algorithm's state.
bool all_finite(const proto::LearnerState& state, std::string* bad) {
  for (const auto& net : state.networks()) {
    for (const float x : net.params()) {
      if (!std::isfinite(x)) return *bad = net.name(), false;
    }
    for (const float x : net.adam().m()) {
      if (!std::isfinite(x)) return *bad = net.name() + " (m)", false;
    }
    for (const float x : net.adam().v()) {
      if (!std::isfinite(x)) return *bad = net.name() + " (v)", false;
    }
  }
  return true;
}

class CapturedLog {
 public:
  CapturedLog()
      : sink_(std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(10000)),
        previous_(spdlog::default_logger()) {
    spdlog::set_default_logger(std::make_shared<spdlog::logger>("captured", sink_));
  }
  ~CapturedLog() { spdlog::set_default_logger(previous_); }
  int lines_with(const std::string& text) const {
    int n = 0;
    for (const std::string& line : sink_->last_formatted()) {
      n += line.find(text) != std::string::npos;
    }
    return n;
  }

 private:
  std::shared_ptr<spdlog::sinks::ringbuffer_sink_mt> sink_;
  std::shared_ptr<spdlog::logger> previous_;
};

TEST(NonFinite, AHugeActorLearningRateIsCountedSkippedAndKeepsWeightsFinite) {
  for (const std::string algorithm : {"maddpg", "cimaddpg", "maac"}) {
    SCOPED_TRACE(algorithm);
    CapturedLog log;
    auto cfg = cfg_for(algorithm);
    cfg.mutable_train()->set_actor_lr(1e30f);
    auto algo = make_algorithm(cfg, kLayout);
    EXPECT_EQ(metric(*algo, "nonfinite/gradients"), 0);
    Rng rng(7);
    run_rounds(*algo, 12, rng);
    const NonFiniteTotals t = algo->nonfinite();
    EXPECT_GT(t.gradients + t.weights, 0u);
    EXPECT_EQ(metric(*algo, "nonfinite/losses"), static_cast<double>(t.losses));
    EXPECT_EQ(metric(*algo, "nonfinite/gradients"), static_cast<double>(t.gradients));
    EXPECT_EQ(metric(*algo, "nonfinite/weights"), static_cast<double>(t.weights));
    EXPECT_GT(metric(*algo, "agent0/actor/nonfinite_steps"), 0);
    proto::LearnerState state;
    algo->save(&state);
    std::string bad;
    EXPECT_TRUE(all_finite(state, &bad)) << bad;
    // Logged once per network, naming it, however many steps were skipped.
    EXPECT_EQ(log.lines_with("network agent0/actor:"), 1);
    EXPECT_GT(metric(*algo, "agent0/actor/nonfinite_steps"), 1);
    // The same run with a sane rate meets none.
    auto sane = make_algorithm(cfg_for(algorithm), kLayout);
    Rng rng2(7);
    run_rounds(*sane, 12, rng2);
    EXPECT_EQ(sane->nonfinite().gradients + sane->nonfinite().weights + sane->nonfinite().losses,
              0u);
  }
}

TEST(NonFinite, ACheckpointHoldingNaNIsRefusedNamingTheNetwork) {
  auto algo = make_algorithm(cfg_for("maddpg"), kLayout);
  proto::LearnerState state;
  algo->save(&state);
  for (auto& net : *state.mutable_networks()) {
    if (net.name() == "agent1/actor") net.set_params(3, std::nanf(""));
  }
  auto fresh = make_algorithm(cfg_for("maddpg"), kLayout);
  try {
    fresh->load(state);
    FAIL() << "a NaN weight was loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "network 'agent1/actor' holds a non-finite value (nan) at index 3"),
              std::string::npos)
        << e.what();
  }
  proto::LearnerState moments;
  algo->save(&moments);
  for (auto& net : *moments.mutable_networks()) {
    if (net.name() == "agent0/critic_ex") net.mutable_adam()->set_v(0, INFINITY);
  }
  try {
    fresh->load(moments);
    FAIL() << "an infinite moment was loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("optimiser state of network 'agent0/critic_ex'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace cimarl
