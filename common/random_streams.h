// Every random stream of a run, in one place. A stream is Rng::derive(run seed, id); two
// purposes that share an id draw the same numbers, so the ids are laid out in fields that
// cannot meet:
//
//   id = incarnation << 32 | worker << 16 | low      (incarnation, worker < 2^16)
//
//   low < 0x1000            environment `low` of that worker process (kMaxEnvsPerWorker)
//   low = 0x4001            that worker's rollout (exploration noise, action sampling)
//   worker = incarnation = 0, low >= 0x1000: the learner and replay, one id each below;
//                           agent i's stream is 0x2000 + i (kMaxAgents)
//   id >= 2^48              evaluation: env k of an evaluation is kEvalBase + k; 2^48 - 1 is
//                           the evaluation's own (unused without exploration)
//
// Worker 0's first incarnation has the ids of the single-process trainer (env k is k, its
// rollout 0x4001), so `cimarl train` and a one-worker run draw the same episodes. The
// single-process ids are those every earlier version used (recorded runs stay bit-identical);
// other workers' env streams moved. Before this layout env k of worker w was 1000 w + k +
// 10^6 incarnation: worker 4's env 97 drew the learner's actor initialisation (0x1001) and
// worker 8's env 192 agent 0's noise (0x2000).
// tests/common/random_streams_test.cc enumerates the ids and checks that none repeats.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace cimarl::streams {

inline constexpr uint64_t kMaxEnvsPerWorker = 0x1000;
inline constexpr uint64_t kMaxAgents = 0x1000;
inline constexpr uint64_t kMaxWorkerId = 0xFFFF;
inline constexpr uint64_t kMaxIncarnation = 0xFFFF;

// The learner's and replay's streams (worker and incarnation fields 0).
inline constexpr uint64_t kActorInit = 0x1001;      // actors and extrinsic critics
inline constexpr uint64_t kIntrinsicInit = 0x1002;  // intrinsic critics (dual critic)
inline constexpr uint64_t kAgentBase = 0x2000;      // agent i: 0x2000 + i
inline constexpr uint64_t kRndInit = 0x3001;        // RND target and predictor networks
inline constexpr uint64_t kRollout = 0x4001;        // in a worker's fields: its rollout
inline constexpr uint64_t kTrainerSample = 0x5001;  // cimarl train's replay sampling
inline constexpr uint64_t kReplaySample = 0x5101;   // the replay service's sampling
inline constexpr uint64_t kPeriodicEval = 0x6001;   // seeds of the periodic evaluations
inline constexpr uint64_t kEvalBase = 1ull << 48;   // evaluation env k: kEvalBase + k

inline uint64_t worker_fields(uint64_t worker, uint64_t incarnation) {
  if (worker > kMaxWorkerId || incarnation > kMaxIncarnation) {
    throw std::out_of_range("random streams: worker id " + std::to_string(worker) +
                            " or incarnation " + std::to_string(incarnation) +
                            " above the 65,535 the stream layout holds");
  }
  return incarnation << 32 | worker << 16;
}

// The first environment stream of a worker process; env k (< kMaxEnvsPerWorker) adds k.
inline uint64_t env_base(uint64_t worker, uint64_t incarnation) {
  return worker_fields(worker, incarnation);
}

inline uint64_t rollout(uint64_t worker, uint64_t incarnation) {
  return worker_fields(worker, incarnation) | kRollout;
}

inline uint64_t agent(uint64_t i) {
  if (i >= kMaxAgents) {
    throw std::out_of_range("random streams: agent " + std::to_string(i) + " of at most " +
                            std::to_string(kMaxAgents));
  }
  return kAgentBase + i;
}

}  // namespace cimarl::streams
