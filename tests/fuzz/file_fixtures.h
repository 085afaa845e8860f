// What the file-decoder fuzz targets and the seed generator agree on: the run each decoder
// reads for (algorithm configs and layout of checkpoints, the replay buffer a snapshot
// restores into, the config `--set` values apply to).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "common/proto/config.pb.h"
#include "common/transition.h"

namespace cimarl::fuzz {

// Checkpoint inputs: byte 0 picks the algorithm (modulo the count), the rest is the file.
constexpr std::array<const char*, 5> kCheckpointAlgorithms = {"ddpg", "maddpg", "cimaddpg", "maac",
                                                              "cimaac"};
// A small run of `algorithm` (narrow networks, so loading stays cheap).
config::ExperimentConfig checkpoint_config(const std::string& algorithm);
constexpr TransitionLayout kCheckpointLayout{2, 3, 2};

// Replay snapshots restore into a buffer of this layout and capacity.
constexpr TransitionLayout kSnapshotLayout{2, 3, 2};
constexpr int64_t kSnapshotCapacity = 16;

// The config `--set` assignments are applied to (a full one, as loaded from configs/).
config::ExperimentConfig override_base_config();

}  // namespace cimarl::fuzz
