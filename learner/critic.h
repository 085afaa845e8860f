// A critic under training, whatever its network (an Mlp in the MADDPG family, the attention
// critic in MAAC): its parameters, their Polyak target, the gradient buffer, Adam, the
// workspace of the online network's passes, the round's regression targets and its slot in
// the algorithm's NonFiniteCounter. An algorithm's extrinsic critic and the curious
// algorithms' intrinsic critic are two of these, each with its own workspace.
#pragma once

#include <utility>
#include <vector>

#include "nn/mlp.h"
#include "nn/optim.h"

namespace cimarl {

template <class Workspace>
struct Critic {
  nn::Params params, target, grad;
  nn::Adam adam;
  Workspace ws;
  std::vector<float> target_y;
  int nonfinite_slot = -1;

  // From freshly initialised parameters: the target starts equal to them, the gradient at 0.
  void start(nn::Params initial, const nn::AdamOptions& options) {
    params = std::move(initial);
    target = params;
    grad.assign(params.size(), 0.0f);
    adam = nn::Adam(static_cast<int>(params.size()), options);
  }
};

}  // namespace cimarl
