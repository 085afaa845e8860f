// Rows of the transition layout (common/transition.h) with one value per part, for tests that
// publish transitions of their own (TransitionBlock.rows carries them as they are).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/random.h"
#include "common/transition.h"

namespace cimarl::test_support {

struct RowValues {
  float obs = 0, action = 0, reward = 0, next_obs = 0, terminal = 0;
  float done = 0, frozen = 0;  // every agent's
};

// Sets every agent's done and frozen entries of `count` rows to 0 (rows filled with noise by
// a test become rows of a task without per-agent ends).
inline void clear_agent_flags(const TransitionLayout& layout, float* rows, size_t count) {
  const size_t width = static_cast<size_t>(layout.row_width());
  for (size_t t = 0; t < count; ++t) {
    std::fill_n(rows + t * width + layout.done_offset(), 2 * layout.n_agents, 0.0f);
  }
}

// `count` rows, each with every entry of a part set to that part's value.
inline std::vector<float> filled_rows(const TransitionLayout& layout, uint32_t count,
                                      const RowValues& v) {
  const size_t width = static_cast<size_t>(layout.row_width());
  std::vector<float> rows(count * width);
  for (size_t t = 0; t < count; ++t) {
    float* row = rows.data() + t * width;
    std::fill_n(row + layout.obs_offset(), layout.joint_obs_dim(), v.obs);
    std::fill_n(row + layout.act_offset(), layout.joint_act_dim(), v.action);
    std::fill_n(row + layout.reward_offset(), layout.n_agents, v.reward);
    std::fill_n(row + layout.next_obs_offset(), layout.joint_obs_dim(), v.next_obs);
    std::fill_n(row + layout.done_offset(), layout.n_agents, v.done);
    std::fill_n(row + layout.frozen_offset(), layout.n_agents, v.frozen);
    row[layout.terminal_offset()] = v.terminal;
  }
  return rows;
}

// `count` rows of uniform noise in [-1, 1] with one-hot actions (valid for every algorithm,
// MAAC's categorical actors included), `reward` for every agent, `terminal`, and no agent ends.
inline std::vector<float> noise_rows(const TransitionLayout& layout, int count, Rng& rng,
                                     float reward, float terminal = 0.0f) {
  const size_t width = static_cast<size_t>(layout.row_width());
  std::vector<float> rows(static_cast<size_t>(count) * width);
  for (int b = 0; b < count; ++b) {
    float* row = rows.data() + static_cast<size_t>(b) * width;
    for (size_t k = 0; k < width; ++k) row[k] = static_cast<float>(rng.uniform(-1, 1));
    for (int j = 0; j < layout.n_agents; ++j) {
      float* act = row + layout.act_offset(j);
      std::fill(act, act + layout.act_dim, 0.0f);
      act[rng.below(static_cast<uint64_t>(layout.act_dim))] = 1.0f;
      row[layout.reward_offset(j)] = reward;
    }
    row[layout.terminal_offset()] = terminal;
  }
  clear_agent_flags(layout, rows.data(), static_cast<size_t>(count));
  return rows;
}

}  // namespace cimarl::test_support
