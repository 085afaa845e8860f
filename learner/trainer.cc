#include "learner/trainer.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "common/config.h"
#include "common/files.h"
#include "common/random_streams.h"
#include "common/tensorboard/tags.h"
#include "learner/checkpoint.h"
#include "learner/state_io.h"

namespace cimarl {
namespace {

constexpr int kKeepCheckpoints = 3;

std::string replay_snapshot_path(const std::string& run_dir) {
  return run_dir + "/replay.snapshot";
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

Trainer::Trainer(const config::ExperimentConfig& cfg, TrainerOptions options)
    : opt_(std::move(options)) {
  init(cfg);
  if (opt_.write_files) {
    make_dirs(opt_.run_dir);
    write_file_atomic(opt_.run_dir + "/config.pbtxt", to_text(cfg_));
  }
}

Trainer::Trainer(const proto::Checkpoint& ckpt, const config::ExperimentConfig& cfg,
                 TrainerOptions options)
    : opt_(std::move(options)) {
  init(cfg);
  algorithm_->load(ckpt.learner());
  episodes_ = ckpt.episodes();
  env_steps_ = ckpt.env_steps();
  steps_since_update_ = ckpt.steps_since_update();
  load_rng(ckpt.rngs(), "rollout", worker_->rng());
  load_rng(ckpt.rngs(), "sample", sample_rng_);
  worker_->set_policy(algorithm_->policy().block(), algorithm_->policy().version());
  worker_->resume({{ckpt.env_rng().begin(), ckpt.env_rng().end()},
                   {ckpt.env_episodes().begin(), ckpt.env_episodes().end()}});
  const std::string snap = replay_snapshot_path(opt_.run_dir);
  bool restored = false;
  if (std::filesystem::exists(snap)) {
    try {
      require_inside(opt_.run_dir, snap);  // never a link planted in the run to elsewhere
      ReplayBuffer probe(replay_->layout(), replay_->capacity());
      probe.restore(read_file(snap), snap);
      if (probe.total_added() == ckpt.replay_total_added()) {
        replay_->restore(read_file(snap), snap);
        restored = true;
      } else {
        spdlog::warn("{}: holds {} transitions ever added, the checkpoint expects {}; not used",
                     snap, probe.total_added(), ckpt.replay_total_added());
      }
    } catch (const std::exception& e) {
      spdlog::warn("replay snapshot refused: {}", e.what());
    }
  }
  if (!restored) spdlog::warn("resuming with an empty replay buffer (warm-up starts again)");
  next_log_ =
      (episodes_ / cfg_.train().log_every_episodes() + 1) * cfg_.train().log_every_episodes();
  next_checkpoint_ = (episodes_ / cfg_.train().checkpoint_every_episodes() + 1) *
                     cfg_.train().checkpoint_every_episodes();
  periodic_eval_->resume_at(episodes_);
  spdlog::info("resumed at episode {}, {} env steps, {} updates, replay {}", episodes_, env_steps_,
               algorithm_->updates(), replay_->size());
}

void Trainer::init(const config::ExperimentConfig& cfg) {
  cfg_ = cfg;
  auto env =
      opt_.make_env ? opt_.make_env(sim::env_options(cfg)) : sim::make_env(sim::env_options(cfg));
  const sim::EnvSpec spec = env->spec();
  const TransitionLayout layout{spec.n_agents, spec.obs_dim, spec.act_dim};
  PolicyShape ps{spec.n_agents, spec.obs_dim, spec.act_dim, cfg.network().hidden(),
                 cfg.network().layers()};
  ps.action_mode = action_mode_for(cfg.algorithm());  // maac: one-hot categorical actions
  worker_ = std::make_unique<RolloutWorker>(std::move(env), ps, cfg.train().gumbel_temperature(),
                                            Rng::derive(cfg.seed(), streams::rollout(0, 0)),
                                            cfg.rollout().threads());
  algorithm_ = make_algorithm(cfg, layout);
  worker_->set_policy(algorithm_->policy().block(), algorithm_->policy().version());
  replay_ = std::make_unique<ReplayBuffer>(layout, cfg.train().replay_capacity());
  sample_rng_ = Rng::derive(cfg.seed(), streams::kTrainerSample);
  warmup_ = cfg.train().warmup_transitions() >= 0
                ? cfg.train().warmup_transitions()
                : static_cast<int64_t>(cfg.train().batch_size()) * spec.episode_length;
  rows_.resize(static_cast<size_t>(worker_->num_envs()) * layout.row_width());
  const int nb = algorithm_->batches_per_round(), bs = algorithm_->batch_size();
  batches_.assign(nb, std::vector<float>(static_cast<size_t>(bs) * layout.row_width()));
  for (auto& b : batches_) batch_ptrs_.push_back(b.data());
  indices_.resize(bs);
  sum_metrics_.assign(spec.metric_names.size(), 0.0);
  progress_metric_ =
      sim::metric_index(spec, cfg.train().progress_metric(), "train.progress_metric", "Trainer");
  next_log_ = cfg.train().log_every_episodes();
  next_checkpoint_ = cfg.train().checkpoint_every_episodes();
  periodic_eval_ = std::make_unique<PeriodicEval>(cfg, spec.metric_names, opt_.make_env);
}

std::vector<Metric> Trainer::csv_columns() const {
  std::vector<Metric> columns = algorithm_->metrics();
  const std::vector<Metric>& eval = periodic_eval_->columns();
  columns.insert(columns.end(), eval.begin(), eval.end());
  return columns;
}

Trainer::~Trainer() = default;

void Trainer::update_round() {
  for (int u = 0; u < cfg_.train().updates_per_round(); ++u) {
    for (auto& batch : batches_) {
      replay_->sample_indices(sample_rng_, algorithm_->batch_size(), indices_.data());
      replay_->gather(indices_.data(), algorithm_->batch_size(), batch.data());
    }
    algorithm_->update_round(batch_ptrs_.data());
  }
  worker_->set_policy(algorithm_->policy().block(), algorithm_->policy().version());
}

void Trainer::maybe_update() {
  while (steps_since_update_ >= cfg_.train().steps_per_update()) {
    steps_since_update_ -= cfg_.train().steps_per_update();
    if (replay_->size() >= warmup_) update_round();
  }
}

void Trainer::step_once() {
  worker_->step(rows_.data());
  replay_->add(rows_.data(), worker_->num_envs());
  env_steps_ += worker_->num_envs();
  steps_since_update_ += worker_->num_envs();
  for (const auto& ep : worker_->finished()) {
    ++episodes_;
    sum_return_ += ep.episode_return;
    for (size_t i = 0; i < sum_metrics_.size(); ++i) sum_metrics_[i] += ep.metrics[i];
    ++logged_episodes_;
    // Exponential averages over roughly the last 100 episodes for the progress line.
    recent_return_ += 0.01 * (ep.episode_return - recent_return_);
    const double shown = progress_metric_ >= 0 ? ep.metrics[progress_metric_] : 0.0;
    recent_metric_ += 0.01 * (shown - recent_metric_);
  }
  maybe_update();
}

void Trainer::run_until_updates(int64_t updates) {
  while (algorithm_->updates() < updates) step_once();
}

void Trainer::run(int64_t total_episodes) {
  start_ = last_progress_ = std::chrono::steady_clock::now();
  progress_steps_ = env_steps_;
  progress_updates_ = algorithm_->updates();
  if (opt_.write_files && csv_ == nullptr) {
    csv_ = std::make_unique<MetricsCsv>(opt_.run_dir + "/metrics.csv",
                                        worker_->env().spec().metric_names, csv_columns());
  }
  if (opt_.write_files && tensorboard_ == nullptr) {
    tensorboard_ = std::make_unique<EventFileWriter>(opt_.run_dir + "/tb/train");
  }
  last_row_s_ = 0;
  last_row_steps_ = env_steps_;
  last_row_updates_ = algorithm_->updates();
  while (episodes_ < total_episodes) {
    step_once();
    // Episode counts change only in steps where some env ended an episode.
    if (worker_->finished().empty()) continue;
    periodic_eval_->maybe_run(episodes_, algorithm_->policy().block());
    if (episodes_ >= next_log_) {
      log_metrics(false);
      while (next_log_ <= episodes_) next_log_ += cfg_.train().log_every_episodes();
    }
    if (opt_.write_files && episodes_ >= next_checkpoint_ && episodes_ < total_episodes) {
      save(false);
      while (next_checkpoint_ <= episodes_) {
        next_checkpoint_ += cfg_.train().checkpoint_every_episodes();
      }
    }
    if (opt_.progress && seconds_since(last_progress_) > 0.5) print_progress(false);
    if (opt_.stop != nullptr && opt_.stop->load()) {
      spdlog::info("stop requested: saving at episode {}", episodes_);
      break;
    }
  }
  if (logged_episodes_ > 0) log_metrics(true);
  if (tensorboard_ != nullptr) {
    tensorboard_->close();  // everything queued is on disk, or the run stops naming the file
    tensorboard_->check();
    tensorboard_.reset();
  }
  if (opt_.progress) print_progress(true);
  if (opt_.write_files) save(true);
}

void Trainer::log_metrics(bool /*force*/) {
  if (csv_ == nullptr || logged_episodes_ == 0) return;
  const double n = static_cast<double>(logged_episodes_);
  EpisodeSummary s{episodes_,       env_steps_,  algorithm_->updates(), seconds_since(start_),
                   sum_return_ / n, sum_metrics_};
  for (double& m : s.metrics) m /= n;
  csv_->write(s, csv_columns());
  write_tensorboard_row(s);
  sum_return_ = 0;
  std::fill(sum_metrics_.begin(), sum_metrics_.end(), 0.0);
  logged_episodes_ = 0;
}

void Trainer::write_tensorboard_row(const EpisodeSummary& s) {
  if (tensorboard_ == nullptr) return;
  tensorboard_->check();  // an earlier row that could not be written stops the run
  const std::vector<std::string>& names = worker_->env().spec().metric_names;
  const double dt = std::max(1e-9, s.wall_s - last_row_s_);
  std::vector<Scalar> row;
  row.reserve(8 + names.size() + algorithm_->metrics().size() + periodic_eval_->columns().size());
  row.push_back({"train/return", s.episode_return});
  for (size_t i = 0; i < names.size(); ++i) row.push_back({"train/" + names[i], s.metrics[i]});
  for (const Metric& m : algorithm_->metrics()) row.push_back({metric_tag(m.name), m.value});
  for (const Metric& m : periodic_eval_->take_fresh()) row.push_back({metric_tag(m.name), m.value});
  row.push_back({"system/env_steps_per_s", (s.env_steps - last_row_steps_) / dt});
  row.push_back({"system/updates_per_s", (s.updates - last_row_updates_) / dt});
  row.push_back({"system/episodes", static_cast<double>(s.episodes)});
  row.push_back({"system/updates", static_cast<double>(s.updates)});
  row.push_back({"system/replay_size", static_cast<double>(replay_->size())});
  row.push_back({"system/tb_dropped", static_cast<double>(tensorboard_->dropped())});
  tensorboard_->add(s.env_steps, std::move(row));
  tensorboard_->flush();
  last_row_s_ = s.wall_s;
  last_row_steps_ = s.env_steps;
  last_row_updates_ = s.updates;
}

void Trainer::print_progress(bool final_line) {
  const double dt = std::max(1e-9, seconds_since(last_progress_));
  const double sps = (env_steps_ - progress_steps_) / dt;
  const double ups = (algorithm_->updates() - progress_updates_) / dt;
  double r_int = 0;
  for (const auto& m : algorithm_->metrics()) {
    if (m.name == "intrinsic/global_raw") r_int = m.value;
  }
  const bool tty = isatty(STDERR_FILENO) != 0;
  const std::string shown =
      progress_metric_ >= 0 ? worker_->env().spec().metric_names[progress_metric_] : "";
  std::fprintf(stderr,
               "%s[train] %s %s | ep %lld/%lld | %.0f steps/s | %.1f upd/s | return %.2f | "
               "%s %.2f | r_int %.3f%s",
               tty ? "\r" : "", cfg_.algorithm().c_str(), cfg_.scenario().c_str(),
               static_cast<long long>(episodes_), static_cast<long long>(cfg_.train().episodes()),
               sps, ups, recent_return_, progress_metric_ >= 0 ? shown.c_str() : "-",
               recent_metric_, r_int, (final_line || !tty) ? "\n" : "   ");
  std::fflush(stderr);
  last_progress_ = std::chrono::steady_clock::now();
  progress_steps_ = env_steps_;
  progress_updates_ = algorithm_->updates();
}

proto::Checkpoint Trainer::make_checkpoint() const {
  proto::Checkpoint c;
  c.set_format_version(1);
  c.set_config_text(to_text(cfg_));
  c.set_scenario(cfg_.scenario());
  c.set_algorithm(cfg_.algorithm());
  c.set_episodes(episodes_);
  c.set_env_steps(env_steps_);
  c.set_steps_since_update(steps_since_update_);
  c.set_replay_total_added(replay_->total_added());
  algorithm_->save(c.mutable_learner());
  save_rng(c.mutable_rngs(), "rollout", worker_->rng());
  save_rng(c.mutable_rngs(), "sample", sample_rng_);
  const RolloutResumeState resume = worker_->resume_state();
  c.mutable_env_rng()->Add(resume.env_rng.begin(), resume.env_rng.end());
  c.mutable_env_episodes()->Add(resume.env_episodes.begin(), resume.env_episodes.end());
  return c;
}

void Trainer::save(bool with_replay) {
  make_dirs(checkpoint_dir(opt_.run_dir));
  if (with_replay) {
    write_file_atomic(replay_snapshot_path(opt_.run_dir),
                      {replay_->serialize_header(), replay_->serialized_rows()});
  }
  write_checkpoint(checkpoint_path(opt_.run_dir, episodes_), make_checkpoint());
  prune_checkpoints(opt_.run_dir, kKeepCheckpoints, episodes_);
}

}  // namespace cimarl
