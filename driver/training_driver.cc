#include "driver/training_driver.h"

#include "common/config.h"
#include "common/files.h"
#include "common/tensorboard/tags.h"
#include "learner/checkpoint.h"

namespace cimarl {

TrainingDriver::TrainingDriver(const config::ExperimentConfig& cfg, const TransitionLayout& layout,
                               const std::vector<std::string>& metric_names, int episode_length,
                               TrainingDriverOptions options)
    : cfg_(cfg),
      options_(std::move(options)),
      metric_names_(metric_names),
      algorithm_(make_algorithm(cfg, layout)),
      limiter_(RateLimiter::from_config(
          cfg, episode_length, algorithm_->batches_per_round() * cfg.train().updates_per_round())),
      periodic_eval_(std::make_unique<PeriodicEval>(cfg, metric_names, options_.make_env)),
      next_log_(cfg.train().log_every_episodes()),
      next_checkpoint_(cfg.train().checkpoint_every_episodes()) {}

TrainingDriver::~TrainingDriver() = default;

void TrainingDriver::resume(const proto::Checkpoint& ckpt) {
  algorithm_->load(ckpt.learner());
  const int64_t every_log = cfg_.train().log_every_episodes();
  const int64_t every_ckpt = cfg_.train().checkpoint_every_episodes();
  next_log_ = (ckpt.episodes() / every_log + 1) * every_log;
  next_checkpoint_ = (ckpt.episodes() / every_ckpt + 1) * every_ckpt;
  periodic_eval_->resume_at(ckpt.episodes());
}

void TrainingDriver::update_round(const std::function<const float* const*(int)>& batches) {
  for (int u = 0; u < cfg_.train().updates_per_round(); ++u) algorithm_->update_round(batches(u));
}

void TrainingDriver::open_files() {
  if (csv_ == nullptr) {
    csv_ = std::make_unique<MetricsCsv>(options_.run_dir + "/metrics.csv", metric_names_,
                                        csv_columns());
  }
  if (tensorboard_ == nullptr) {
    tensorboard_ =
        std::make_unique<EventFileWriter>(options_.run_dir + "/tb/" + options_.tensorboard_role);
  }
}

void TrainingDriver::close_tensorboard() {
  if (tensorboard_ == nullptr) return;
  tensorboard_->close();  // everything queued is on disk, or the run stops naming the file
  tensorboard_->check();
  tensorboard_.reset();
}

std::vector<Metric> TrainingDriver::csv_columns() const {
  std::vector<Metric> columns = algorithm_->metrics();
  const std::vector<Metric>& eval = periodic_eval_->columns();
  columns.insert(columns.end(), eval.begin(), eval.end());
  return columns;
}

void TrainingDriver::maybe_evaluate(int64_t episodes) {
  periodic_eval_->maybe_run(episodes, algorithm_->policy().block());
}

bool TrainingDriver::take_log_due(int64_t episodes) {
  if (episodes < next_log_) return false;
  while (next_log_ <= episodes) next_log_ += cfg_.train().log_every_episodes();
  return true;
}

void TrainingDriver::log(const EpisodeSummary& s, std::vector<Scalar> extra) {
  if (csv_ != nullptr) csv_->write(s, csv_columns());
  if (tensorboard_ == nullptr) return;
  tensorboard_->check();  // an earlier row that could not be written stops the run
  const std::vector<Metric> fresh = periodic_eval_->take_fresh();
  std::vector<Scalar> row;
  row.reserve(1 + s.metrics.size() + algorithm_->metrics().size() + fresh.size() + extra.size());
  row.push_back({"train/return", s.episode_return});
  for (size_t i = 0; i < metric_names_.size() && i < s.metrics.size(); ++i) {
    row.push_back({"train/" + metric_names_[i], s.metrics[i]});
  }
  for (const Metric& m : algorithm_->metrics()) row.push_back({metric_tag(m.name), m.value});
  for (const Metric& m : fresh) row.push_back({metric_tag(m.name), m.value});
  for (Scalar& x : extra) row.push_back(std::move(x));
  tensorboard_->add(s.env_steps, std::move(row));
  tensorboard_->flush();
}

bool TrainingDriver::take_checkpoint_due(int64_t episodes) {
  if (episodes < next_checkpoint_) return false;
  while (next_checkpoint_ <= episodes) {
    next_checkpoint_ += cfg_.train().checkpoint_every_episodes();
  }
  return true;
}

proto::Checkpoint TrainingDriver::checkpoint(int64_t episodes, int64_t env_steps) const {
  proto::Checkpoint c;
  c.set_format_version(1);
  c.set_config_text(to_text(cfg_));
  c.set_scenario(cfg_.scenario());
  c.set_algorithm(cfg_.algorithm());
  c.set_episodes(episodes);
  c.set_env_steps(env_steps);
  algorithm_->save(c.mutable_learner());
  return c;
}

void TrainingDriver::save_checkpoint(const proto::Checkpoint& c) {
  make_dirs(checkpoint_dir(options_.run_dir));
  write_checkpoint(checkpoint_path(options_.run_dir, c.episodes()), c);
  prune_checkpoints(options_.run_dir, kKeepCheckpoints, c.episodes());
}

}  // namespace cimarl
