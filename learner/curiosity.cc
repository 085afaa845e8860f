#include "learner/curiosity.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "learner/agent_rows.h"
#include "learner/state_io.h"
#include "nn/functions.h"

namespace cimarl {

nn::Mlp Curiosity::net_for(int input_dim) const {
  nn::MlpShape s;
  s.input = input_dim;
  s.hidden = {cfg_.rnd_hidden(), cfg_.rnd_hidden()};
  s.output = cfg_.rnd_output();
  return nn::Mlp(s);
}

Curiosity::Curiosity(const config::CuriosityConfig& cfg, const TransitionLayout& layout, int batch,
                     Rng& init_rng)
    : cfg_(cfg), layout_(layout), batch_(batch) {
  const int n = layout.n_agents;
  nn::AdamOptions opt;
  opt.lr = cfg.rnd_lr();
  for (int m = 0; m <= n; ++m) {
    Model model;
    model.input_offset = m == 0 ? layout.next_obs_offset(0) : layout.next_obs_offset(m - 1);
    model.input_dim = m == 0 ? layout.joint_obs_dim() : layout.obs_dim;
    nets_.push_back(net_for(model.input_dim));
    const nn::Mlp& net = nets_.back();
    model.target.resize(net.num_params());
    model.predictor.resize(net.num_params());
    const float relu_gain = std::sqrt(2.0f);
    net.init_orthogonal(model.target.data(), init_rng, relu_gain, 1.0f);
    net.init_orthogonal(model.predictor.data(), init_rng, relu_gain, 1.0f);
    model.adam = nn::Adam(net.num_params(), opt);
    nonfinite_.add((m == 0 ? "rnd/global" : "rnd/agent" + std::to_string(m - 1)) + "/predictor");
    model.input_stats = RunningMeanStd(model.input_dim);
    model.error_stats = RunningMeanStd(1);
    models_.push_back(std::move(model));
  }
  size_t max_params = 0;
  for (const auto& net : nets_) max_params = std::max<size_t>(max_params, net.num_params());
  grad_sum_.resize(max_params);
  const nn::Mlp& widest = nets_[0];  // the global model has the widest input
  slots_.resize(n);
  for (auto& s : slots_) {
    s.input.resize(layout.joint_obs_dim(), batch);
    s.target_ws = nn::MlpWorkspace(widest.shape(), batch);
    s.predictor_ws = nn::MlpWorkspace(widest.shape(), batch);
    s.grad_out.resize(cfg.rnd_output(), batch);
    s.errors.resize(static_cast<size_t>(n + 1) * batch);
    s.grads.resize(n + 1);
    for (int m = 0; m <= n; ++m) s.grads[m].resize(nets_[m].num_params());
    s.r_cur.resize(batch);
    s.weights.resize(batch);
    s.active.resize(batch);
  }
  scaled_.resize(static_cast<size_t>(n + 1) * batch);
  raw_mean_.assign(n + 1, 0);
  norm_mean_.assign(n + 1, 0);
  weight_mean_.assign(n, 0);
  r_cur_mean_.assign(n, 0);
}

void Curiosity::compute(const float* const* batches, ThreadPool& pool) {
  observe(batches);
  pool.run(num_slots(), [&](int k) { compute_errors(k, batches[k]); });
  assign();
}

void Curiosity::observe(const float* const* batches) {
  const int w = layout_.row_width();
  std::vector<float> column;
  for (auto& model : models_) {
    if (cfg_.normalizer_samples() > 0 && model.input_stats.count() >= cfg_.normalizer_samples()) {
      continue;
    }
    column.resize(static_cast<size_t>(model.input_dim) * batch_);
    for (int k = 0; k < num_slots(); ++k) {
      for (int b = 0; b < batch_; ++b) {
        std::copy_n(batches[k] + static_cast<size_t>(b) * w + model.input_offset, model.input_dim,
                    column.data() + static_cast<size_t>(b) * model.input_dim);
      }
      model.input_stats.update(column.data(), batch_);
    }
  }
}

void Curiosity::compute_errors(int slot, const float* rows) {
  Slot& s = slots_[slot];
  const int w = layout_.row_width();
  const float clip = cfg_.obs_clip();
  for (int m = 0; m < num_models(); ++m) {
    Model& model = models_[m];
    const nn::Mlp& net = nets_[m];
    const int d = model.input_dim;
    float* x = s.input.data();  // used as d x batch
    for (int i = 0; i < d; ++i) {
      const float mean = static_cast<float>(model.input_stats.mean(i));
      const float inv_std = static_cast<float>(1.0 / model.input_stats.std(i));
      for (int b = 0; b < batch_; ++b) {
        const float v =
            (rows[static_cast<size_t>(b) * w + model.input_offset + i] - mean) * inv_std;
        x[static_cast<size_t>(b) * d + i] = std::clamp(v, -clip, clip);
      }
    }
    net.forward(model.target.data(), x, batch_, s.target_ws);
    net.forward(model.predictor.data(), x, batch_, s.predictor_ws);
    float* e = s.errors.data() + static_cast<size_t>(m) * batch_;
    const int out = net.shape().output;
    nn::column_l2_distance(s.predictor_ws.output().data(), s.target_ws.output().data(), out, batch_,
                           e);
    nn::column_l2_distance_mean_backward(s.predictor_ws.output().data(),
                                         s.target_ws.output().data(), e, out, batch_,
                                         s.grad_out.data());
    if (m > 0) {  // an agent's own model learns only from the rows where that agent acted
      const int n_active = active_rows(rows, layout_, m - 1, batch_, s.active.data());
      nn::mask_columns(s.grad_out.data(), out, batch_, s.active.data(), n_active);
    }
    std::fill(s.grads[m].begin(), s.grads[m].end(), 0.0f);
    net.backward(model.predictor.data(), x, s.grad_out.data(), s.predictor_ws, s.grads[m].data(),
                 nullptr);
  }
}

void Curiosity::gcam(const float* global, const float* individual, int n_agents, int batch,
                     int agent, float* weights, float* out) {
  for (int b = 0; b < batch; ++b) {
    float mx = individual[b];
    for (int j = 1; j < n_agents; ++j) {
      mx = std::max(mx, individual[static_cast<size_t>(j) * batch + b]);
    }
    float sum = 0;
    for (int j = 0; j < n_agents; ++j) {
      sum += std::exp(individual[static_cast<size_t>(j) * batch + b] - mx);
    }
    const float p = std::exp(individual[static_cast<size_t>(agent) * batch + b] - mx) / sum;
    weights[b] = p;
    out[b] = p * global[b];
  }
}

void Curiosity::assign() {
  const int n = layout_.n_agents;
  // Error normalisers see every error of the round before any is scaled by them.
  for (int m = 0; m < num_models(); ++m) {
    for (int k = 0; k < n; ++k) {
      models_[m].error_stats.update(slots_[k].errors.data() + static_cast<size_t>(m) * batch_,
                                    batch_);
    }
  }
  std::fill(raw_mean_.begin(), raw_mean_.end(), 0.0);
  std::fill(norm_mean_.begin(), norm_mean_.end(), 0.0);
  std::vector<float>& scaled = scaled_;
  double max_p_sum = 0, entropy_sum = 0;
  const bool raw_reward = !cfg_.normalized_reward();
  for (int k = 0; k < n; ++k) {
    Slot& s = slots_[k];
    for (int m = 0; m <= n; ++m) {
      const float inv =
          cfg_.normalize_errors() ? static_cast<float>(1.0 / models_[m].error_stats.std()) : 1.0f;
      double raw = 0, norm = 0;
      for (int b = 0; b < batch_; ++b) {
        const float e = s.errors[static_cast<size_t>(m) * batch_ + b];
        scaled[static_cast<size_t>(m) * batch_ + b] = e * inv;
        raw += e;
        norm += e * inv;
      }
      raw_mean_[m] += raw / (static_cast<double>(batch_) * n);
      norm_mean_[m] += norm / (static_cast<double>(batch_) * n);
    }
    // The softmax always sees the normalised individual errors; the reward is made of
    // normalised or raw errors (curiosity.normalized_reward).
    const float* individual = scaled.data() + batch_;
    const float* global = raw_reward ? s.errors.data() : scaled.data();
    for (int b = 0; b < batch_; ++b) {
      float mx = individual[b];
      for (int j = 1; j < n; ++j) {
        mx = std::max(mx, individual[static_cast<size_t>(j) * batch_ + b]);
      }
      double z = 0, ez = 0;  // sum of exp(x - mx) and of (x - mx) exp(x - mx)
      for (int j = 0; j < n; ++j) {
        const double d = individual[static_cast<size_t>(j) * batch_ + b] - mx;
        const double e = std::exp(d);
        z += e;
        ez += d * e;
      }
      max_p_sum += 1.0 / z;                 // the largest P_i = exp(0) / z
      entropy_sum += std::log(z) - ez / z;  // H(P) = -sum P log P
    }
    const float* individual_reward = raw_reward ? s.errors.data() + batch_ : individual;
    switch (cfg_.assignment()) {
      case config::CuriosityConfig::GCAM:
        gcam(global, individual, n, batch_, k, s.weights.data(), s.r_cur.data());
        break;
      case config::CuriosityConfig::UNIFORM:
        for (int b = 0; b < batch_; ++b) {
          s.weights[b] = 1.0f / n;
          s.r_cur[b] = global[b] / n;
        }
        break;
      case config::CuriosityConfig::INDIVIDUAL:
        for (int b = 0; b < batch_; ++b) {
          s.weights[b] = 1.0f;
          s.r_cur[b] = individual_reward[static_cast<size_t>(k) * batch_ + b];
        }
        break;
    }
    double wsum = 0, rsum = 0;
    for (int b = 0; b < batch_; ++b) {
      s.r_cur[b] *= cfg_.intrinsic_scale();
      wsum += s.weights[b];
      rsum += s.r_cur[b];
    }
    weight_mean_[k] = wsum / batch_;
    r_cur_mean_[k] = rsum / batch_;
  }
  gcam_max_p_ = max_p_sum / (static_cast<double>(batch_) * n);
  gcam_entropy_ = entropy_sum / (static_cast<double>(batch_) * n);
  // Predictors: the mean of the round's per-batch gradients, one Adam step per model.
  for (int m = 0; m <= n; ++m) {
    const int np = nets_[m].num_params();
    std::fill_n(grad_sum_.begin(), np, 0.0f);
    for (int k = 0; k < n; ++k) {
      for (int p = 0; p < np; ++p) grad_sum_[p] += slots_[k].grads[m][p];
    }
    for (int p = 0; p < np; ++p) grad_sum_[p] /= static_cast<float>(n);
    nonfinite_.record(m, 0.0, models_[m].adam.step(models_[m].predictor.data(), grad_sum_.data()));
  }
}

void Curiosity::append_metrics(std::vector<Metric>& out) const {
  const int n = layout_.n_agents;
  out.push_back({"intrinsic/global_raw", raw_mean_[0]});
  out.push_back({"intrinsic/global_norm", norm_mean_[0]});
  // Sharpness of the softmax over the normalised individual errors (the weights GCAM
  // applies): 1/N and log N when flat, 1 and 0 when one agent takes all.
  out.push_back({"intrinsic/gcam_max_p", gcam_max_p_});
  out.push_back({"intrinsic/gcam_entropy", gcam_entropy_});
  for (int j = 0; j < n; ++j) {
    const std::string a = std::to_string(j);
    out.push_back({"intrinsic/agent" + a + "_raw", raw_mean_[j + 1]});
    out.push_back({"intrinsic/agent" + a + "_norm", norm_mean_[j + 1]});
    out.push_back({"intrinsic/agent" + a + "_weight", weight_mean_[j]});
    out.push_back({"intrinsic/agent" + a + "_reward", r_cur_mean_[j]});
  }
  nonfinite_.append_metrics(out, false);
}

void Curiosity::save(proto::LearnerState* out) const {
  for (int m = 0; m < num_models(); ++m) {
    const std::string name = m == 0 ? "rnd/global" : "rnd/agent" + std::to_string(m - 1);
    const Model& model = models_[m];
    save_network(out, name + "/target", model.target, nullptr);
    save_network(out, name + "/predictor", model.predictor, &model.adam);
    save_stats(out, name + "/input", model.input_stats);
    save_stats(out, name + "/error", model.error_stats);
  }
}

void Curiosity::load(const proto::LearnerState& in) {
  for (int m = 0; m < num_models(); ++m) {
    const std::string name = m == 0 ? "rnd/global" : "rnd/agent" + std::to_string(m - 1);
    Model& model = models_[m];
    load_network(in, name + "/target", model.target, nullptr);
    load_network(in, name + "/predictor", model.predictor, &model.adam);
    load_stats(in, name + "/input", model.input_stats);
    load_stats(in, name + "/error", model.error_stats);
  }
}

}  // namespace cimarl
