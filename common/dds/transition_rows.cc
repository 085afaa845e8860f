#include "common/dds/transition_rows.h"

#include <algorithm>

namespace cimarl {

void block_to_rows(const cimarl_msg_TransitionBlock& block, const TransitionLayout& layout,
                   float* rows) {
  block_range_to_rows(block, layout, 0, block.count, rows);
}

void block_range_to_rows(const cimarl_msg_TransitionBlock& block, const TransitionLayout& layout,
                         uint32_t first, uint32_t count, float* rows) {
  const int n = layout.n_agents, o = layout.obs_dim, a = layout.act_dim;
  const int width = layout.row_width();
  for (uint32_t i = first; i < first + count; ++i) {
    float* row = rows + static_cast<size_t>(i - first) * width;
    std::copy_n(block.obs._buffer + static_cast<size_t>(i) * n * o, n * o,
                row + layout.obs_offset());
    std::copy_n(block.actions._buffer + static_cast<size_t>(i) * n * a, n * a,
                row + layout.act_offset());
    std::copy_n(block.rewards._buffer + static_cast<size_t>(i) * n, n,
                row + layout.reward_offset());
    std::copy_n(block.next_obs._buffer + static_cast<size_t>(i) * n * o, n * o,
                row + layout.next_obs_offset());
    row[layout.terminal_offset()] = block.terminal._buffer[i] != 0 ? 1.0f : 0.0f;
  }
}

void rows_to_arrays(const float* rows, uint32_t count, const TransitionLayout& layout,
                    uint32_t first, dds::TransitionArrays& arrays) {
  const int n = layout.n_agents, o = layout.obs_dim, a = layout.act_dim;
  const int width = layout.row_width();
  for (uint32_t k = 0; k < count; ++k) {
    const float* row = rows + static_cast<size_t>(k) * width;
    const size_t i = first + k;
    std::copy_n(row + layout.obs_offset(), n * o, arrays.obs.data() + i * n * o);
    std::copy_n(row + layout.act_offset(), n * a, arrays.actions.data() + i * n * a);
    std::copy_n(row + layout.reward_offset(), n, arrays.rewards.data() + i * n);
    std::copy_n(row + layout.next_obs_offset(), n * o, arrays.next_obs.data() + i * n * o);
    arrays.terminal[i] = row[layout.terminal_offset()] != 0.0f ? 1 : 0;
  }
}

}  // namespace cimarl
