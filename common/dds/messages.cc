#include "common/dds/messages.h"

#include <algorithm>

#include "common/checksum.h"

namespace cimarl::dds {

void TransitionArrays::resize(const TransitionShape& new_shape, uint32_t new_count) {
  shape = new_shape;
  count = new_count;
  const size_t per_agent = static_cast<size_t>(new_count) * shape.n_agents;
  obs.resize(per_agent * shape.obs_dim);
  actions.resize(per_agent * shape.act_dim);
  rewards.resize(per_agent);
  next_obs.resize(per_agent * shape.obs_dim);
  terminal.resize(new_count);
}

cimarl_msg_TransitionBlock borrow_block(const TransitionArrays& arrays) {
  cimarl_msg_TransitionBlock block;
  block.count = arrays.count;
  block.n_agents = arrays.shape.n_agents;
  block.obs_dim = arrays.shape.obs_dim;
  block.act_dim = arrays.shape.act_dim;
  block.obs = borrow_sequence(arrays.obs.data(), arrays.obs.size());
  block.actions = borrow_sequence(arrays.actions.data(), arrays.actions.size());
  block.rewards = borrow_sequence(arrays.rewards.data(), arrays.rewards.size());
  block.next_obs = borrow_sequence(arrays.next_obs.data(), arrays.next_obs.size());
  block.terminal = borrow_sequence(arrays.terminal.data(), arrays.terminal.size());
  return block;
}

void copy_block(const cimarl_msg_TransitionBlock& block, TransitionArrays& out) {
  out.shape = {block.n_agents, block.obs_dim, block.act_dim};
  out.count = block.count;
  out.obs.assign(block.obs._buffer, block.obs._buffer + block.obs._length);
  out.actions.assign(block.actions._buffer, block.actions._buffer + block.actions._length);
  out.rewards.assign(block.rewards._buffer, block.rewards._buffer + block.rewards._length);
  out.next_obs.assign(block.next_obs._buffer, block.next_obs._buffer + block.next_obs._length);
  out.terminal.assign(block.terminal._buffer, block.terminal._buffer + block.terminal._length);
}

uint32_t params_checksum(const float* params, size_t n) {
  return crc32c(params, n * sizeof(float));
}

cimarl_msg_PolicyWeights borrow_policy_weights(const std::string& run_id, uint64_t fingerprint,
                                               uint64_t version, const float* params,
                                               size_t num_params) {
  cimarl_msg_PolicyWeights msg;
  msg.run_id = const_cast<char*>(run_id.c_str());
  msg.fingerprint = fingerprint;
  msg.version = version;
  msg.num_params = static_cast<uint32_t>(num_params);
  msg.checksum = params_checksum(params, num_params);
  msg.params = borrow_sequence(params, num_params);
  return msg;
}

}  // namespace cimarl::dds
