// Moving networks, optimiser states, normalisers and random streams in and out of a
// LearnerState by name; a load that finds a missing name or a wrong size throws with both.
#pragma once

#include <string>
#include <vector>

#include "common/random.h"
#include "learner/proto/checkpoint.pb.h"
#include "learner/running_stats.h"
#include "nn/optim.h"

namespace cimarl {

void save_network(proto::LearnerState* out, const std::string& name, const nn::Params& params,
                  const nn::Adam* adam);
void load_network(const proto::LearnerState& in, const std::string& name, nn::Params& params,
                  nn::Adam* adam);
// Same for a network whose parameters live in caller memory of `n` floats.
void load_network(const proto::LearnerState& in, const std::string& name, float* params, int n,
                  nn::Adam* adam);
void save_network(proto::LearnerState* out, const std::string& name, const float* params, int n,
                  const nn::Adam* adam);

void save_stats(proto::LearnerState* out, const std::string& name, const RunningMeanStd& s);
void load_stats(const proto::LearnerState& in, const std::string& name, RunningMeanStd& s);

void save_rng(google::protobuf::RepeatedPtrField<proto::RngState>* out, const std::string& name,
              const Rng& rng);
void load_rng(const google::protobuf::RepeatedPtrField<proto::RngState>& in,
              const std::string& name, Rng& rng);

}  // namespace cimarl
