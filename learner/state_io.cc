#include "learner/state_io.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cimarl {
namespace {

const proto::NetworkState& find_network(const proto::LearnerState& in, const std::string& name) {
  for (const auto& n : in.networks()) {
    if (n.name() == name) return n;
  }
  throw std::runtime_error("checkpoint has no network '" + name + "'");
}

void check_size(const std::string& what, int64_t got, int64_t want) {
  if (got != want) {
    throw std::runtime_error("checkpoint " + what + " has " + std::to_string(got) +
                             " values, this run needs " + std::to_string(want));
  }
}

// A checkpoint is refused if a network holds a NaN or infinity: the learner never writes one
// (nn::Adam refuses such steps), so it is damage or another program's file.
template <typename Values>
void check_finite(const std::string& what, const Values& values) {
  int64_t k = 0;
  for (const float x : values) {
    if (!std::isfinite(x)) {
      throw std::runtime_error("checkpoint " + what + " holds a non-finite value (" +
                               (std::isnan(x) ? std::string("nan") : std::string("inf")) +
                               ") at index " + std::to_string(k) + ": refused");
    }
    ++k;
  }
}

}  // namespace

void save_network(proto::LearnerState* out, const std::string& name, const float* params, int n,
                  const nn::Adam* adam) {
  auto* net = out->add_networks();
  net->set_name(name);
  net->mutable_params()->Add(params, params + n);
  if (adam != nullptr) {
    auto* a = net->mutable_adam();
    a->set_steps(adam->steps());
    a->mutable_m()->Add(adam->first_moment().begin(), adam->first_moment().end());
    a->mutable_v()->Add(adam->second_moment().begin(), adam->second_moment().end());
  }
}

void save_network(proto::LearnerState* out, const std::string& name, const nn::Params& params,
                  const nn::Adam* adam) {
  save_network(out, name, params.data(), static_cast<int>(params.size()), adam);
}

void load_network(const proto::LearnerState& in, const std::string& name, float* params, int n,
                  nn::Adam* adam) {
  const auto& net = find_network(in, name);
  check_size("network '" + name + "'", net.params_size(), n);
  check_finite("network '" + name + "'", net.params());
  std::copy(net.params().begin(), net.params().end(), params);
  if (adam != nullptr) {
    if (!net.has_adam()) {
      throw std::runtime_error("checkpoint network '" + name + "' lacks its optimiser state");
    }
    check_size("optimiser of '" + name + "'", net.adam().m_size(), n);
    check_size("optimiser of '" + name + "'", net.adam().v_size(), n);
    check_finite("optimiser state of network '" + name + "'", net.adam().m());
    check_finite("optimiser state of network '" + name + "'", net.adam().v());
    adam->set_state(net.adam().steps(), {net.adam().m().begin(), net.adam().m().end()},
                    {net.adam().v().begin(), net.adam().v().end()});
  }
}

void load_network(const proto::LearnerState& in, const std::string& name, nn::Params& params,
                  nn::Adam* adam) {
  load_network(in, name, params.data(), static_cast<int>(params.size()), adam);
}

void save_stats(proto::LearnerState* out, const std::string& name, const RunningMeanStd& s) {
  auto* st = out->add_stats();
  st->set_name(name);
  st->set_count(s.count());
  st->mutable_mean()->Add(s.means().begin(), s.means().end());
  st->mutable_var()->Add(s.vars().begin(), s.vars().end());
}

void load_stats(const proto::LearnerState& in, const std::string& name, RunningMeanStd& s) {
  for (const auto& st : in.stats()) {
    if (st.name() != name) continue;
    check_size("normaliser '" + name + "'", st.mean_size(), s.dim());
    check_size("normaliser '" + name + "'", st.var_size(), s.dim());
    s.set_state(st.count(), {st.mean().begin(), st.mean().end()},
                {st.var().begin(), st.var().end()});
    return;
  }
  throw std::runtime_error("checkpoint has no normaliser '" + name + "'");
}

void save_rng(google::protobuf::RepeatedPtrField<proto::RngState>* out, const std::string& name,
              const Rng& rng) {
  auto* r = out->Add();
  r->set_name(name);
  uint64_t s[4];
  rng.get_state(s);
  r->mutable_words()->Add(s, s + 4);
}

void load_rng(const google::protobuf::RepeatedPtrField<proto::RngState>& in,
              const std::string& name, Rng& rng) {
  for (const auto& r : in) {
    if (r.name() != name) continue;
    check_size("random stream '" + name + "'", r.words_size(), 4);
    uint64_t s[4];
    std::copy(r.words().begin(), r.words().end(), s);
    rng.set_state(s);
    return;
  }
  throw std::runtime_error("checkpoint has no random stream '" + name + "'");
}

}  // namespace cimarl
