#include "common/config.h"

#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include "common/files.h"
#include "common/random_streams.h"

namespace cimarl {
namespace {

namespace pb = google::protobuf;

std::string field_names(const pb::Descriptor* d) {
  std::string out;
  for (int i = 0; i < d->field_count(); ++i) {
    if (i) out += ", ";
    out += d->field(i)->name();
  }
  return out;
}

}  // namespace

config::ExperimentConfig parse_config_text(const std::string& text, const std::string& origin) {
  config::ExperimentConfig cfg;
  pb::TextFormat::Parser parser;
  FirstParseError errors;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text, &cfg)) {
    throw ConfigError(origin + ": " + errors.first());
  }
  return cfg;
}

config::ExperimentConfig load_config_file(const std::string& path) {
  std::string text;
  try {
    text = read_file_limited(path, kMaxConfigBytes, "config file");
  } catch (const std::runtime_error& e) {
    throw ConfigError(e.what());
  }
  return parse_config_text(text, path);
}

void apply_override(config::ExperimentConfig& cfg, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("--set '" + assignment + "': expected field.path=value");
  }
  const std::string path = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);

  // Worked on a copy, so that a refused override leaves `cfg` as it was (the walk below marks
  // the sub-messages on its way present).
  config::ExperimentConfig work = cfg;
  pb::Message* msg = &work;
  std::string rest = path;
  while (true) {
    const auto dot = rest.find('.');
    const std::string name = rest.substr(0, dot);
    const pb::Descriptor* desc = msg->GetDescriptor();
    const pb::FieldDescriptor* field = desc->FindFieldByName(name);
    if (field == nullptr) {
      throw ConfigError("--set " + path + ": no field '" + name + "' in " + desc->name() +
                        " (fields: " + field_names(desc) + ")");
    }
    if (field->is_repeated()) {
      throw ConfigError("--set " + path + ": repeated fields cannot be overridden");
    }
    if (dot == std::string::npos) {
      if (field->type() == pb::FieldDescriptor::TYPE_MESSAGE) {
        throw ConfigError("--set " + path + ": '" + name + "' is a message; name one of its " +
                          "fields (" + field_names(field->message_type()) + ")");
      }
      // Let the text-format parser convert the value with its own rules and messages.
      std::string snippet = name + ": ";
      if (field->type() == pb::FieldDescriptor::TYPE_STRING) {
        std::string quoted;
        for (char c : value) {
          if (c == '"' || c == '\\') quoted += '\\';
          quoted += c;
        }
        snippet += "\"" + quoted + "\"";
      } else {
        snippet += value;
      }
      pb::TextFormat::Parser parser;
      parser.AllowPartialMessage(true);
      FirstParseError errors;
      parser.RecordErrorsTo(&errors);
      std::unique_ptr<pb::Message> scratch(msg->New());
      if (!parser.ParseFromString(snippet, scratch.get())) {
        throw ConfigError("--set " + path + ": bad value '" + value + "' for " +
                          field->type_name() + " field (" + errors.first() + ")");
      }
      // The value is one value of this field: "1 algorithm: 'x'" would set a second one.
      std::vector<const pb::FieldDescriptor*> set;
      scratch->GetReflection()->ListFields(*scratch, &set);
      if (set.size() != 1 || set[0] != field) {
        throw ConfigError("--set " + path + ": value '" + value + "' is not one " +
                          field->type_name() + " value (it sets other fields)");
      }
      msg->MergeFrom(*scratch);
      cfg = std::move(work);
      return;
    }
    if (field->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      throw ConfigError("--set " + path + ": '" + name + "' is a " + field->type_name() +
                        " field, it has no field '" + rest.substr(dot + 1) + "'");
    }
    msg = msg->GetReflection()->MutableMessage(msg, field);
    rest = rest.substr(dot + 1);
  }
}

void apply_overrides(config::ExperimentConfig& cfg, const std::vector<std::string>& assignments) {
  for (const auto& a : assignments) apply_override(cfg, a);
}

namespace {

// Upper end of every limits.* field: beyond it a bound no longer bounds memory usefully (and
// samples x instances stays within Cyclone's 32-bit resource limits).
constexpr int32_t kMaxLimit = 1 << 20;

template <typename T>
void require(bool ok, const std::string& origin, const std::string& field, T value,
             const std::string& rule) {
  if (!ok) {
    std::ostringstream os;
    os << origin << ": field " << field << " = " << value << ": " << rule;
    throw ConfigError(os.str());
  }
}

// Every float field set in `m` (and its messages) is finite: NaN or infinity is no setting,
// and fields without a range of their own (maac.reward_scale, curiosity.beta) would pass.
void require_finite(const pb::Message& m, const std::string& prefix, const std::string& origin) {
  const pb::Reflection* r = m.GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  r->ListFields(m, &fields);
  for (const pb::FieldDescriptor* f : fields) {
    if (f->is_repeated()) continue;  // the config has no repeated numbers
    const std::string name = prefix + f->name();
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_FLOAT) {
      require(std::isfinite(r->GetFloat(m, f)), origin, name, r->GetFloat(m, f), "must be finite");
    } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE) {
      require(std::isfinite(r->GetDouble(m, f)), origin, name, r->GetDouble(m, f),
              "must be finite");
    } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      require_finite(r->GetMessage(m, f), name + ".", origin);
    }
  }
}

}  // namespace

void validate(const config::ExperimentConfig& cfg, const std::string& origin) {
  require_finite(cfg, "", origin);
  const auto& t = cfg.train();
  require(t.episodes() >= 0, origin, "train.episodes", t.episodes(), "must be >= 0");
  require(t.batch_size() > 0, origin, "train.batch_size", t.batch_size(), "must be > 0");
  require(t.replay_capacity() >= t.batch_size(), origin, "train.replay_capacity",
          t.replay_capacity(), "must be >= train.batch_size");
  require(t.eval_every_episodes() >= 0, origin, "train.eval_every_episodes",
          t.eval_every_episodes(), "must be >= 0 (0: no evaluation during training)");
  require(t.eval_during_episodes() > 0, origin, "train.eval_during_episodes",
          t.eval_during_episodes(), "must be > 0");
  require(t.eval2_every_episodes() >= 0, origin, "train.eval2_every_episodes",
          t.eval2_every_episodes(), "must be >= 0 (0: no second evaluation schedule)");
  require(t.eval2_episodes() > 0, origin, "train.eval2_episodes", t.eval2_episodes(),
          "must be > 0");
  require(t.eval2_seed() >= -1, origin, "train.eval2_seed", t.eval2_seed(),
          "must be >= 0, or -1 for the run's periodic-evaluation seed");
  require(t.steps_per_update() > 0, origin, "train.steps_per_update", t.steps_per_update(),
          "must be > 0");
  require(t.gamma() >= 0 && t.gamma() <= 1, origin, "train.gamma", t.gamma(), "must be in [0, 1]");
  require(t.tau() > 0 && t.tau() <= 1, origin, "train.tau", t.tau(), "must be in (0, 1]");
  require(t.actor_lr() > 0, origin, "train.actor_lr", t.actor_lr(), "must be > 0");
  require(t.critic_lr() > 0, origin, "train.critic_lr", t.critic_lr(), "must be > 0");
  require(t.grad_clip() > 0, origin, "train.grad_clip", t.grad_clip(), "must be > 0");
  require(t.gumbel_temperature() > 0, origin, "train.gumbel_temperature", t.gumbel_temperature(),
          "must be > 0");
  require(t.updates_per_round() > 0, origin, "train.updates_per_round", t.updates_per_round(),
          "must be > 0");
  require(t.log_every_episodes() > 0, origin, "train.log_every_episodes", t.log_every_episodes(),
          "must be > 0");
  require(t.checkpoint_every_episodes() > 0, origin, "train.checkpoint_every_episodes",
          t.checkpoint_every_episodes(), "must be > 0");
  require(t.eval_episodes() > 0, origin, "train.eval_episodes", t.eval_episodes(), "must be > 0");
  require(t.threads() > 0 && t.threads() <= 64, origin, "train.threads", t.threads(),
          "must be in [1, 64]");
  const auto& n = cfg.network();
  require(n.hidden() > 0, origin, "network.hidden", n.hidden(), "must be > 0");
  require(n.layers() > 0 && n.layers() <= 8, origin, "network.layers", n.layers(),
          "must be in [1, 8]");
  const auto& c = cfg.curiosity();
  require(c.rnd_hidden() > 0, origin, "curiosity.rnd_hidden", c.rnd_hidden(), "must be > 0");
  require(c.rnd_output() > 0, origin, "curiosity.rnd_output", c.rnd_output(), "must be > 0");
  require(c.rnd_lr() > 0, origin, "curiosity.rnd_lr", c.rnd_lr(), "must be > 0");
  require(c.obs_clip() > 0, origin, "curiosity.obs_clip", c.obs_clip(), "must be > 0");
  require(c.beta_decay_rounds() >= 0, origin, "curiosity.beta_decay_rounds", c.beta_decay_rounds(),
          "must be >= 0");
  const auto& ma = cfg.maac();
  require(ma.hidden() > 0, origin, "maac.hidden", ma.hidden(), "must be > 0");
  require(ma.heads() > 0, origin, "maac.heads", ma.heads(), "must be > 0");
  require(ma.reward_scale() > 0, origin, "maac.reward_scale", ma.reward_scale(), "must be > 0");
  require(ma.critic_grad_clip() > 0, origin, "maac.critic_grad_clip", ma.critic_grad_clip(),
          "must be > 0");
  require(ma.critic_weight_decay() >= 0, origin, "maac.critic_weight_decay",
          ma.critic_weight_decay(), "must be >= 0");
  require(!ma.own_defaults(), origin, "maac.own_defaults", "true",
          "no longer supported: it replaced train.* by MAAC's own values whatever they said; "
          "state them in train.* and maac.* (configs/maac_simple_spread_own.pbtxt)");
  const auto& r = cfg.rollout();
  require(r.envs() > 0, origin, "rollout.envs", r.envs(), "must be > 0");
  require(r.envs() <= static_cast<int64_t>(streams::kMaxEnvsPerWorker), origin, "rollout.envs",
          r.envs(), "must be <= 4096 (a worker's environment streams, common/random_streams.h)");
  require(r.threads() > 0 && r.threads() <= r.envs(), origin, "rollout.threads", r.threads(),
          "must be in [1, rollout.envs]");
  const auto& d = cfg.dds();
  require(d.domain() >= 0 && d.domain() <= 232, origin, "dds.domain", d.domain(),
          "must be in [0, 232] (higher ids fall outside the UDP port range)");
  require(d.transitions_per_message() > 0, origin, "dds.transitions_per_message",
          d.transitions_per_message(), "must be > 0");
  const auto& l = cfg.limits();
  const std::pair<const char*, int32_t> limits[] = {
      {"limits.max_pending_requests", l.max_pending_requests()},
      {"limits.max_pending_requests_per_learner", l.max_pending_requests_per_learner()},
      {"limits.max_tracked_workers", l.max_tracked_workers()},
      {"limits.max_worker_reports", l.max_worker_reports()},
      {"limits.max_status_sources", l.max_status_sources()},
      {"limits.transitions_reader_samples", l.transitions_reader_samples()},
      {"limits.requests_reader_samples", l.requests_reader_samples()},
      {"limits.batches_reader_samples", l.batches_reader_samples()},
      {"limits.status_reader_instances", l.status_reader_instances()},
  };
  for (const auto& [field, value] : limits) {
    require(value >= 1 && value <= kMaxLimit, origin, field, value,
            "must be in [1, " + std::to_string(kMaxLimit) + "]");
  }
  require(
      l.max_pending_requests_per_learner() <= l.max_pending_requests(), origin,
      "limits.max_pending_requests_per_learner", l.max_pending_requests_per_learner(),
      "must be <= limits.max_pending_requests (" + std::to_string(l.max_pending_requests()) + ")");
  const std::string& a = cfg.algorithm();
  require(a == "ddpg" || a == "maddpg" || a == "cimaddpg" || a == "maac" || a == "cimaac", origin,
          "algorithm", "'" + a + "'",
          "unknown algorithm (known: ddpg, maddpg, cimaddpg, maac, cimaac)");
}

std::string to_text(const config::ExperimentConfig& cfg) {
  std::string out;
  pb::TextFormat::PrintToString(cfg, &out);
  return out;
}

}  // namespace cimarl
