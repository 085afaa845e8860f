#include "learner/checkpoint.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "common/files.h"
#include "learner/algorithm.h"
#include "tests/support/transition_rows.h"

namespace cimarl {
namespace {

config::ExperimentConfig small_config(const std::string& algorithm) {
  config::ExperimentConfig cfg;
  cfg.set_algorithm(algorithm);
  cfg.set_scenario("simple_spread");
  cfg.mutable_train()->set_batch_size(32);
  cfg.mutable_curiosity()->set_enabled(algorithm == "cimaddpg");
  return cfg;
}

const TransitionLayout kLayout{3, 18, 5};

std::vector<std::vector<float>> batches_for(const Algorithm& algo, Rng& rng) {
  std::vector<std::vector<float>> out(algo.batches_per_round());
  for (auto& b : out) {
    b.resize(static_cast<size_t>(algo.batch_size()) * kLayout.row_width());
    for (auto& v : b) v = static_cast<float>(rng.uniform(-1, 1));
    test_support::clear_agent_flags(kLayout, b.data(), static_cast<size_t>(algo.batch_size()));
  }
  return out;
}

void run_rounds(Algorithm& algo, int rounds, Rng& rng) {
  for (int r = 0; r < rounds; ++r) {
    auto b = batches_for(algo, rng);
    std::vector<const float*> p;
    p.reserve(b.size());

    for (auto& x : b) p.push_back(x.data());
    algo.update_round(p.data());
  }
}

proto::Checkpoint checkpoint_of(const Algorithm& algo) {
  proto::Checkpoint c;
  c.set_format_version(1);
  c.set_episodes(42);
  algo.save(c.mutable_learner());
  return c;
}

std::string temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("cimarl_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  make_dirs(d.string());
  return d.string();
}

TEST(Checkpoint, RoundTripIsBitForBitAndResumesIdentically) {
  for (const std::string algorithm : {"ddpg", "maddpg", "cimaddpg"}) {
    SCOPED_TRACE(algorithm);
    auto a = make_algorithm(small_config(algorithm), kLayout);
    Rng data(7);
    run_rounds(*a, 3, data);
    const std::string bytes = encode_checkpoint(checkpoint_of(*a));
    const proto::Checkpoint back = decode_checkpoint(bytes, "mem");
    auto b = make_algorithm(small_config(algorithm), kLayout);
    b->load(back.learner());
    EXPECT_EQ(encode_checkpoint(checkpoint_of(*b)), bytes);
    EXPECT_EQ(b->updates(), 3);
    EXPECT_EQ(b->policy().version(), a->policy().version());
    // The next update is the same for the original and the restored learner.
    Rng d1(99), d2(99);
    run_rounds(*a, 1, d1);
    run_rounds(*b, 1, d2);
    EXPECT_EQ(a->policy().block(), b->policy().block());
    EXPECT_EQ(encode_checkpoint(checkpoint_of(*a)), encode_checkpoint(checkpoint_of(*b)));
  }
}

TEST(Checkpoint, TruncatedAndCorruptedFilesAreRefused) {
  auto a = make_algorithm(small_config("maddpg"), kLayout);
  const std::string bytes = encode_checkpoint(checkpoint_of(*a));
  auto refused = [](const std::string& b) -> std::string {
    try {
      decode_checkpoint(b, "run/ckpt.pb");
    } catch (const CheckpointError& e) {
      return e.what();
    }
    return "";
  };
  std::string msg = refused(bytes.substr(0, bytes.size() / 2));
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  EXPECT_NE(msg.find("run/ckpt.pb"), std::string::npos) << msg;
  msg = refused(bytes.substr(0, 5));
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x01;
  msg = refused(flipped);
  EXPECT_NE(msg.find("corrupted"), std::string::npos) << msg;
  msg = refused("definitely not a checkpoint, long enough for a header");
  EXPECT_NE(msg.find("not a cimarl checkpoint"), std::string::npos) << msg;
}

TEST(Checkpoint, LoadingIntoOtherShapesOrAlgorithmsIsRefused) {
  auto a = make_algorithm(small_config("maddpg"), kLayout);
  const proto::Checkpoint c = checkpoint_of(*a);
  auto other = make_algorithm(small_config("cimaddpg"), kLayout);
  EXPECT_THROW(other->load(c.learner()), std::runtime_error);
  auto cfg = small_config("maddpg");
  cfg.mutable_network()->set_hidden(32);
  auto narrow = make_algorithm(cfg, kLayout);
  try {
    narrow->load(c.learner());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("values"), std::string::npos) << e.what();
  }
}

TEST(Checkpoint, LatestSkipsADamagedNewestFile) {
  const std::string run = temp_dir("ckpt_latest");
  auto a = make_algorithm(small_config("maddpg"), kLayout);
  proto::Checkpoint c = checkpoint_of(*a);
  make_dirs(checkpoint_dir(run));
  c.set_episodes(100);
  write_checkpoint(checkpoint_path(run, 100), c);
  c.set_episodes(200);
  write_checkpoint(checkpoint_path(run, 200), c);
  // Damage the newest: truncate it.
  const std::string newest = checkpoint_path(run, 200);
  const std::string bytes = read_file(newest);
  write_file_atomic(newest, bytes.substr(0, bytes.size() - 10));
  std::string used;
  const proto::Checkpoint got = read_latest_checkpoint(run, &used);
  EXPECT_EQ(got.episodes(), 100);
  EXPECT_EQ(used, checkpoint_path(run, 100));
  // A run directory with nothing intact is refused.
  write_file_atomic(checkpoint_path(run, 100), "x");
  EXPECT_THROW(read_latest_checkpoint(run, nullptr), CheckpointError);
  std::filesystem::remove_all(run);
}

// Pruning orders by step, not by name: ckpt-99999999999.pb (11 digits) is newer than
// ckpt-0000000500.pb; and checkpoints past the one just written (left by a run resumed from
// an earlier one) go, so the run's own newest is never the one removed.
TEST(Checkpoint, PruneKeepsTheNewestBySteps) {
  const std::string run = temp_dir("ckpt_prune");
  make_dirs(checkpoint_dir(run));
  const std::string wide = checkpoint_dir(run) + "/ckpt-99999999999.pb";
  for (const int64_t step : {100, 500, 900}) write_file_atomic(checkpoint_path(run, step), "c");
  write_file_atomic(wide, "c");
  EXPECT_EQ(list_checkpoints(run),
            (std::vector<std::string>{checkpoint_path(run, 100), checkpoint_path(run, 500),
                                      checkpoint_path(run, 900), wide}));
  prune_checkpoints(run, 2);
  EXPECT_EQ(list_checkpoints(run), (std::vector<std::string>{checkpoint_path(run, 900), wide}));

  // A run resumed at 300 (the later ones damaged) writes 400: 400 is kept, 900 and the wide
  // one go.
  for (const int64_t step : {200, 300, 400}) write_file_atomic(checkpoint_path(run, step), "c");
  prune_checkpoints(run, 2, 400);
  EXPECT_EQ(list_checkpoints(run),
            (std::vector<std::string>{checkpoint_path(run, 300), checkpoint_path(run, 400)}));
  std::filesystem::remove_all(run);
}

// A checkpoint that is a link to a file outside the run is refused, not read.
TEST(Checkpoint, LatestRefusesALinkThatLeavesTheRun) {
  const std::string run = temp_dir("ckpt_link");
  const std::string outside = temp_dir("ckpt_link_outside");
  auto a = make_algorithm(small_config("maddpg"), kLayout);
  write_checkpoint(outside + "/elsewhere.pb", checkpoint_of(*a));
  make_dirs(checkpoint_dir(run));
  std::filesystem::create_symlink(outside + "/elsewhere.pb", checkpoint_path(run, 100));
  try {
    read_latest_checkpoint(run, nullptr);
    FAIL() << "a link out of the run was read";
  } catch (const CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("leads out of " + run), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(run);
  std::filesystem::remove_all(outside);
}

}  // namespace
}  // namespace cimarl
