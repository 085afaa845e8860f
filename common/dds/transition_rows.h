// Between the wire layout of a TransitionBlock (idl/cimarl.idl: obs [count][agent][obs_dim],
// ...) and the rows of the replay layout (replay/transition.h), in both directions.
#pragma once

#include <cstdint>

#include "common/dds/messages.h"
#include "idl/cimarl.h"
#include "replay/transition.h"

namespace cimarl {

// Wire block (validated) -> `count` rows of the replay layout.
void block_to_rows(const cimarl_msg_TransitionBlock& block, const TransitionLayout& layout,
                   float* rows);
// Transitions [first, first + count) of the block -> `count` rows.
void block_range_to_rows(const cimarl_msg_TransitionBlock& block, const TransitionLayout& layout,
                         uint32_t first, uint32_t count, float* rows);
// `count` rows -> arrays[first .. first+count) (arrays already sized for them).
void rows_to_arrays(const float* rows, uint32_t count, const TransitionLayout& layout,
                    uint32_t first, dds::TransitionArrays& arrays);

}  // namespace cimarl
