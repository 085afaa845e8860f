#include "driver/trainer.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "common/config.h"
#include "common/files.h"
#include "common/random_streams.h"
#include "learner/state_io.h"

namespace cimarl {
namespace {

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
  driver_->resume(ckpt);
  episodes_ = ckpt.episodes();
  env_steps_ = ckpt.env_steps();
  steps_since_update_ = ckpt.steps_since_update();
  load_rng(ckpt.rngs(), "rollout", worker_->rng());
  load_rng(ckpt.rngs(), "sample", sample_rng_);
  const Algorithm& algorithm = driver_->algorithm();
  worker_->set_policy(algorithm.policy().block(), algorithm.policy().version());
  worker_->resume({{ckpt.env_rng().begin(), ckpt.env_rng().end()},
                   {ckpt.env_episodes().begin(), ckpt.env_episodes().end()}});
  const std::string snap = replay_snapshot_path(opt_.run_dir);
  bool restored = false;
  if (std::filesystem::exists(snap)) {
    try {
      require_inside(opt_.run_dir, snap);  // never a link planted in the run to elsewhere
      const std::string bytes = read_file(snap);
      // The header says whose snapshot it is; the rows are restored only if it is this one's.
      const int64_t total_added = ReplayBuffer::read_header(bytes, snap).total_added;
      if (total_added == ckpt.replay_total_added()) {
        replay_->restore(bytes, snap);
        restored = true;
      } else {
        spdlog::warn("{}: holds {} transitions ever added, the checkpoint expects {}; not used",
                     snap, total_added, ckpt.replay_total_added());
      }
    } catch (const std::exception& e) {
      spdlog::warn("replay snapshot refused: {}", e.what());
    }
  }
  if (!restored) spdlog::warn("resuming with an empty replay buffer (warm-up starts again)");
  spdlog::info("resumed at episode {}, {} env steps, {} updates, replay {}", episodes_, env_steps_,
               algorithm.updates(), replay_->size());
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
  driver_ =
      std::make_unique<TrainingDriver>(cfg, layout, spec.metric_names, spec.episode_length,
                                       TrainingDriverOptions{opt_.run_dir, "train", opt_.make_env});
  const Algorithm& algorithm = driver_->algorithm();
  worker_->set_policy(algorithm.policy().block(), algorithm.policy().version());
  replay_ = std::make_unique<ReplayBuffer>(layout, cfg.train().replay_capacity());
  sample_rng_ = Rng::derive(cfg.seed(), streams::kTrainerSample);
  rows_.resize(static_cast<size_t>(worker_->num_envs()) * layout.row_width());
  const int nb = algorithm.batches_per_round(), bs = algorithm.batch_size();
  batches_.assign(nb, std::vector<float>(static_cast<size_t>(bs) * layout.row_width()));
  for (auto& b : batches_) batch_ptrs_.push_back(b.data());
  indices_.resize(bs);
  sum_metrics_.assign(spec.metric_names.size(), 0.0);
  progress_metric_ =
      sim::metric_index(spec, cfg.train().progress_metric(), "train.progress_metric", "Trainer");
}

Trainer::~Trainer() = default;

void Trainer::update_round() {
  const int batch_size = driver_->algorithm().batch_size();
  driver_->update_round([&](int /*update*/) {
    for (auto& batche : batches_) {
      replay_->sample_indices(sample_rng_, batch_size, indices_.data());
      replay_->gather(indices_.data(), batch_size, batche.data());
    }
    return batch_ptrs_.data();
  });
  const Algorithm& algorithm = driver_->algorithm();
  worker_->set_policy(algorithm.policy().block(), algorithm.policy().version());
}

void Trainer::maybe_update() {
  const int64_t rounds = driver_->rate_limiter().rounds_due(&steps_since_update_, replay_->size());
  for (int64_t r = 0; r < rounds; ++r) update_round();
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
  while (driver_->algorithm().updates() < updates) step_once();
}

void Trainer::run(int64_t total_episodes) {
  const Algorithm& algorithm = driver_->algorithm();
  start_ = last_progress_ = std::chrono::steady_clock::now();
  progress_steps_ = env_steps_;
  progress_updates_ = algorithm.updates();
  if (opt_.write_files) driver_->open_files();
  last_row_s_ = 0;
  last_row_steps_ = env_steps_;
  last_row_updates_ = algorithm.updates();
  while (episodes_ < total_episodes) {
    step_once();
    // Episode counts change only in steps where some env ended an episode.
    if (worker_->finished().empty()) continue;
    driver_->maybe_evaluate(episodes_);
    if (driver_->take_log_due(episodes_)) log_metrics();
    if (opt_.write_files && episodes_ < total_episodes && driver_->take_checkpoint_due(episodes_)) {
      save(false);
    }
    if (opt_.progress && seconds_since(last_progress_) > 0.5) print_progress(false);
    if (opt_.stop != nullptr && opt_.stop->load()) {
      spdlog::info("stop requested: saving at episode {}", episodes_);
      break;
    }
  }
  if (logged_episodes_ > 0) log_metrics();
  driver_->close_tensorboard();
  if (opt_.progress) print_progress(true);
  if (opt_.write_files) save(true);
}

void Trainer::log_metrics() {
  if (logged_episodes_ == 0) return;
  const double n = static_cast<double>(logged_episodes_);
  EpisodeSummary s{
      episodes_,       env_steps_,  driver_->algorithm().updates(), seconds_since(start_),
      sum_return_ / n, sum_metrics_};
  for (double& m : s.metrics) m /= n;
  driver_->log(s, system_scalars(s));
  sum_return_ = 0;
  std::fill(sum_metrics_.begin(), sum_metrics_.end(), 0.0);
  logged_episodes_ = 0;
}

std::vector<Scalar> Trainer::system_scalars(const EpisodeSummary& s) {
  const EventFileWriter* tensorboard = driver_->tensorboard();
  if (tensorboard == nullptr) return {};
  const double dt = std::max(1e-9, s.wall_s - last_row_s_);
  std::vector<Scalar> row = {
      {"system/env_steps_per_s", (s.env_steps - last_row_steps_) / dt},
      {"system/updates_per_s", (s.updates - last_row_updates_) / dt},
      {"system/episodes", static_cast<double>(s.episodes)},
      {"system/updates", static_cast<double>(s.updates)},
      {"system/replay_size", static_cast<double>(replay_->size())},
      {"system/tb_dropped", static_cast<double>(tensorboard->dropped())},
  };
  last_row_s_ = s.wall_s;
  last_row_steps_ = s.env_steps;
  last_row_updates_ = s.updates;
  return row;
}

void Trainer::print_progress(bool final_line) {
  const double dt = std::max(1e-9, seconds_since(last_progress_));
  const double sps = (env_steps_ - progress_steps_) / dt;
  const double ups = (driver_->algorithm().updates() - progress_updates_) / dt;
  double r_int = 0;
  for (const auto& m : driver_->algorithm().metrics()) {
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
  progress_updates_ = driver_->algorithm().updates();
}

proto::Checkpoint Trainer::make_checkpoint() const {
  proto::Checkpoint c = driver_->checkpoint(episodes_, env_steps_);
  c.set_steps_since_update(steps_since_update_);
  c.set_replay_total_added(replay_->total_added());
  save_rng(c.mutable_rngs(), "rollout", worker_->rng());
  save_rng(c.mutable_rngs(), "sample", sample_rng_);
  const RolloutResumeState resume = worker_->resume_state();
  c.mutable_env_rng()->Add(resume.env_rng.begin(), resume.env_rng.end());
  c.mutable_env_episodes()->Add(resume.env_episodes.begin(), resume.env_episodes.end());
  return c;
}

void Trainer::save(bool with_replay) {
  if (with_replay) {
    make_dirs(opt_.run_dir);
    write_file_atomic(replay_snapshot_path(opt_.run_dir),
                      {replay_->serialize_header(), replay_->serialized_rows()});
  }
  driver_->save_checkpoint(make_checkpoint());
}

}  // namespace cimarl
