// Which rows of a sampled batch an agent's losses use (common/transition.h, "frozen_i").
#pragma once

#include "common/transition.h"

namespace cimarl {

// mask[b] = 1 where agent `agent` acted in row b of the batch (frozen_i = 0), 0 where its own
// episode was over before that step; returns how many rows it acted in. `rows` is row-major,
// batch x layout.row_width().
inline int active_rows(const float* rows, const TransitionLayout& layout, int agent, int batch,
                       float* mask) {
  const int width = layout.row_width(), frozen = layout.frozen_offset(agent);
  int active = 0;
  for (int b = 0; b < batch; ++b) {
    const bool acted = rows[static_cast<long>(b) * width + frozen] == 0.0f;
    mask[b] = acted ? 1.0f : 0.0f;
    active += acted ? 1 : 0;
  }
  return active;
}

}  // namespace cimarl
