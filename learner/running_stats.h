// Running mean and variance per dimension (parallel merge of batch moments, as in
// OpenAI's RunningMeanStd), for RND input normalisation and intrinsic-error scaling.
#pragma once

#include <cmath>
#include <vector>

namespace cimarl {

class RunningMeanStd {
 public:
  explicit RunningMeanStd(int dim = 1) : mean_(dim, 0.0), var_(dim, 1.0) {}

  int dim() const { return static_cast<int>(mean_.size()); }
  double count() const { return count_; }
  double mean(int i = 0) const { return mean_[i]; }
  double var(int i = 0) const { return var_[i]; }
  double std(int i = 0) const { return std::sqrt(var_[i] + 1e-8); }

  // Merges a batch of `n` samples given column-major as dim x n at `x`.
  void update(const float* x, int n) {
    if (n <= 0) return;
    const int d = dim();
    for (int i = 0; i < d; ++i) {
      double s = 0;
      for (int b = 0; b < n; ++b) s += x[static_cast<size_t>(b) * d + i];
      const double bm = s / n;
      double s2 = 0;
      for (int b = 0; b < n; ++b) {
        const double dv = x[static_cast<size_t>(b) * d + i] - bm;
        s2 += dv * dv;
      }
      merge(i, bm, s2 / n, n);
    }
    count_ += n;
  }

  // State for checkpoints.
  const std::vector<double>& means() const { return mean_; }
  const std::vector<double>& vars() const { return var_; }
  void set_state(double count, std::vector<double> mean, std::vector<double> var) {
    count_ = count;
    mean_ = std::move(mean);
    var_ = std::move(var);
  }

 private:
  void merge(int i, double batch_mean, double batch_var, int n) {
    const double total = count_ + n;
    const double delta = batch_mean - mean_[i];
    const double m_a = var_[i] * count_;
    const double m_b = batch_var * n;
    mean_[i] += delta * n / total;
    var_[i] = (m_a + m_b + delta * delta * count_ * n / total) / total;
  }

  double count_ = 1e-4;  // as OpenAI's: a tiny prior so the first batch dominates
  std::vector<double> mean_;
  std::vector<double> var_;
};

}  // namespace cimarl
