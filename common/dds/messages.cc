#include "common/dds/messages.h"

#include "common/checksum.h"

namespace cimarl::dds {

cimarl_msg_TransitionBlock borrow_rows(const TransitionLayout& layout, const float* rows,
                                       uint32_t count) {
  cimarl_msg_TransitionBlock block;
  block.count = count;
  block.n_agents = static_cast<uint32_t>(layout.n_agents);
  block.obs_dim = static_cast<uint32_t>(layout.obs_dim);
  block.act_dim = static_cast<uint32_t>(layout.act_dim);
  block.rows = borrow_sequence(rows, static_cast<size_t>(count) * layout.row_width());
  return block;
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
