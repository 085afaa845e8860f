// Filling messages without hidden copies: sequences borrowed from caller memory for writing.
#pragma once

#include <cstdint>
#include <string>

#include "common/transition.h"
#include "idl/cimarl.h"

namespace cimarl::dds {

// A sequence that points at `data` without owning it (_release = false): Cyclone only
// reads it while serialising inside dds_write. `data` must outlive the write call.
inline dds_sequence_float borrow_sequence(const float* data, size_t n) {
  return {static_cast<uint32_t>(n), static_cast<uint32_t>(n), const_cast<float*>(data), false};
}
inline dds_sequence_double borrow_sequence(const double* data, size_t n) {
  return {static_cast<uint32_t>(n), static_cast<uint32_t>(n), const_cast<double*>(data), false};
}

// A block of `count` rows of `layout` (common/transition.h, the wire layout of
// TransitionBlock.rows) that borrows `rows` for writing: `rows` must outlive the write.
cimarl_msg_TransitionBlock borrow_rows(const TransitionLayout& layout, const float* rows,
                                       uint32_t count);

// A PolicyWeights message borrowing `params`, with num_params and the crc32c checksum set.
// `run_id` must outlive the write.
cimarl_msg_PolicyWeights borrow_policy_weights(const std::string& run_id, uint64_t fingerprint,
                                               uint64_t version, const float* params,
                                               size_t num_params);

// crc32c of `n` floats' bytes, as carried in PolicyWeights.checksum.
uint32_t params_checksum(const float* params, size_t n);

}  // namespace cimarl::dds
