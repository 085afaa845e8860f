// TensorBoard tags of cimarl's metrics, grouped by prefix: train/ (returns, the scenario's
// metrics, losses, Q values), explore/ (curiosity: intrinsic rewards, GCAM), system/
// (throughput, lag, queues, drops; named by the roles), eval/ and eval2/ (the two periodic
// evaluation schedules).
#pragma once

#include <string>

namespace cimarl {

// An algorithm's metric name -> its tag: intrinsic/x -> explore/x, eval/x and eval2/x stay, else
// train/<name> (agent0/critic_loss -> train/agent0/critic_loss).
std::string metric_tag(const std::string& name);

}  // namespace cimarl
