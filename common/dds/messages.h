// Filling and copying messages without hidden copies: sequences borrowed from caller
// memory for writing, owning arrays for what a reader keeps.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "idl/cimarl.h"

namespace cimarl::dds {

// A sequence that points at `data` without owning it (_release = false): Cyclone only
// reads it while serialising inside dds_write. `data` must outlive the write call.
inline dds_sequence_float borrow_sequence(const float* data, size_t n) {
  return {static_cast<uint32_t>(n), static_cast<uint32_t>(n), const_cast<float*>(data), false};
}
inline dds_sequence_octet borrow_sequence(const uint8_t* data, size_t n) {
  return {static_cast<uint32_t>(n), static_cast<uint32_t>(n), const_cast<uint8_t*>(data), false};
}
inline dds_sequence_double borrow_sequence(const double* data, size_t n) {
  return {static_cast<uint32_t>(n), static_cast<uint32_t>(n), const_cast<double*>(data), false};
}

// The shapes every transition of an experiment has.
struct TransitionShape {
  uint32_t n_agents = 0;
  uint32_t obs_dim = 0;
  uint32_t act_dim = 0;

  size_t floats_per_transition() const {
    return static_cast<size_t>(n_agents) * (2 * obs_dim + act_dim + 1);
  }
  bool operator==(const TransitionShape& o) const {
    return n_agents == o.n_agents && obs_dim == o.obs_dim && act_dim == o.act_dim;
  }
};

// `count` transitions in the wire layout of idl/cimarl.idl (obs [count][agent][obs_dim], ...).
struct TransitionArrays {
  TransitionShape shape;
  uint32_t count = 0;
  std::vector<float> obs, actions, rewards, next_obs;
  std::vector<uint8_t> terminal;

  // Sizes every array for `count` transitions (contents unspecified where grown).
  void resize(const TransitionShape& new_shape, uint32_t new_count);
};

// A block whose sequences borrow the arrays (for writing; `arrays` must outlive the write).
cimarl_msg_TransitionBlock borrow_block(const TransitionArrays& arrays);

// Copies a received block (call validate() first) into `out`, reusing its capacity.
void copy_block(const cimarl_msg_TransitionBlock& block, TransitionArrays& out);

// A PolicyWeights message borrowing `params`, with num_params and the crc32c checksum set.
// `run_id` must outlive the write.
cimarl_msg_PolicyWeights borrow_policy_weights(const std::string& run_id, uint64_t fingerprint,
                                               uint64_t version, const float* params,
                                               size_t num_params);

// crc32c of `n` floats' bytes, as carried in PolicyWeights.checksum.
uint32_t params_checksum(const float* params, size_t n);

}  // namespace cimarl::dds
