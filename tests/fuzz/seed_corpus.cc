// Writes the seed corpus of every fuzz target (small valid inputs, one file each) and the
// dictionary of config field names: `fuzz_seed_corpus OUT_DIR` makes OUT_DIR/<target>/seed-*
// and OUT_DIR/config.dict. tests/fuzz/corpus/ is its output, committed.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <google/protobuf/descriptor.h>

#include "common/config.h"
#include "common/dds/messages.h"
#include "common/files.h"
#include "common/tensorboard/event_writer.h"
#include "learner/algorithm.h"
#include "learner/checkpoint.h"
#include "replay/service_snapshot.h"
#include "tests/fuzz/dds_fuzz.h"
#include "tests/fuzz/file_fixtures.h"

using namespace cimarl;
using namespace cimarl::fuzz;
namespace pb = google::protobuf;

namespace {

std::string g_out;

void seed(const std::string& target, const std::string& name, const std::string& bytes) {
  make_dirs(g_out + "/" + target);
  write_file_atomic(g_out + "/" + target + "/seed-" + name, bytes);
}

// Valid rows of `count` transitions of the fuzz experiment's layout; the last one terminal.
struct Block {
  std::vector<float> rows;
  uint32_t count;
  explicit Block(uint32_t n) : count(n) {
    const TransitionLayout& l = fuzz_experiment().layout;
    const size_t width = static_cast<size_t>(l.row_width());
    rows.assign(n * width, 0.0f);
    float v = 0;
    for (size_t t = 0; t < n; ++t) {
      float* row = rows.data() + t * width;
      for (int k = 0; k < l.joint_obs_dim(); ++k) row[l.obs_offset() + k] = (v += 0.25f) - 2;
      for (int k = 0; k < l.joint_act_dim(); ++k) row[l.act_offset() + k] = (k % 5) * 0.25f;
      for (int j = 0; j < l.n_agents; ++j) row[l.reward_offset(j)] = -0.5f * (t * l.n_agents + j);
      for (int k = 0; k < l.joint_obs_dim(); ++k) row[l.next_obs_offset() + k] = (v += 0.5f);
      row[l.terminal_offset()] = t + 1 == n ? 1.0f : 0.0f;
    }
  }
  cimarl_msg_TransitionBlock block() const {
    return dds::borrow_rows(fuzz_experiment().layout, rows.data(), count);
  }
};

constexpr uint8_t kAllOwn = kOwnIdentity | kOwnShape | kDerivedLengths | kOwnChecksum;

// Writes the three seeds of a message; each must decode (fields, or Cyclone's CDR path) to a
// message the receiver accepts, else the seeds would not start where they should.
template <typename Msg, typename Validate>
void dds_seeds(const std::string& target, const Msg& msg, const dds_topic_descriptor_t& desc,
               Validate validate) {
  const std::pair<const char*, std::string> seeds[] = {{"fields-own", encode_fields(msg, kAllOwn)},
                                                       {"fields-explicit", encode_fields(msg, 0)},
                                                       {"cdr", encode_cdr(&msg, desc)}};
  for (const auto& [name, bytes] : seeds) {
    bool accepted = false;
    with_message<Msg>(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), desc,
                      [&](const Msg& m) { accepted = validate(m) == dds::DropReason::kNone; });
    if (!accepted) throw std::runtime_error(target + " seed " + name + " is not accepted");
    seed(target, name, bytes);
  }
}

void message_seeds() {
  const FuzzExperiment& e = fuzz_experiment();
  char* run_id = const_cast<char*>(e.identity.run_id.c_str());
  {
    Block b(3);
    cimarl_msg_TransitionBatch m{};
    m.run_id = run_id;
    m.fingerprint = e.identity.fingerprint;
    m.worker_id = 1;
    m.sequence_number = 5;
    m.policy_version = 2;
    m.transitions = b.block();
    dds_seeds("transition_batch", m, cimarl_msg_TransitionBatch_desc,
              [&](const auto& x) { return dds::validate(x, e.identity, e.layout); });
  }
  {
    Block b(e.batch_size);
    cimarl_msg_SampleBatch m{};
    m.run_id = run_id;
    m.fingerprint = e.identity.fingerprint;
    m.request_id = 9;
    m.batch_index = 1;
    m.replay_size = 1000;
    m.transitions = b.block();
    dds_seeds("sample_batch", m, cimarl_msg_SampleBatch_desc,
              [&](const auto& x) { return dds::validate(x, e.identity, e.layout, e.batch_size); });
  }
  {
    cimarl_msg_SampleRequest m{};
    m.run_id = run_id;
    m.fingerprint = e.identity.fingerprint;
    m.request_id = 3;
    m.batch_size = 1024;
    m.n_batches = 6;
    dds_seeds("sample_request", m, cimarl_msg_SampleRequest_desc,
              [&](const auto& x) { return dds::validate(x, e.identity); });
  }
  {
    std::vector<float> params(e.num_params);
    for (size_t i = 0; i < params.size(); ++i) params[i] = 0.01f * static_cast<float>(i) - 0.3f;
    const cimarl_msg_PolicyWeights m = dds::borrow_policy_weights(
        e.identity.run_id, e.identity.fingerprint, 4, params.data(), params.size());
    dds_seeds("policy_weights", m, cimarl_msg_PolicyWeights_desc,
              [&](const auto& x) { return dds::validate(x, e.identity, e.num_params); });
  }
  {
    std::string experiment =
        "scenario=simple_spread agents=3 obs_dim=18 act_dim=5 algorithm=maddpg wire=3";
    std::string role = "worker";
    const std::vector<double> metrics = {1.5, 0.25};
    cimarl_msg_Status m{};
    m.run_id = run_id;
    m.fingerprint = e.identity.fingerprint;
    m.experiment = experiment.data();
    m.role = role.data();
    m.instance_id = 2;
    m.process_id = 1234;
    m.env_steps = 5000;
    m.episodes = 200;
    m.episode_return = -12.5;
    m.episode_metrics = dds::borrow_sequence(metrics.data(), metrics.size());
    m.policy_version = 7;
    dds_seeds("status", m, cimarl_msg_Status_desc,
              [&](const auto& x) { return dds::validate(x, e.identity, e.n_metrics); });
    std::string replay = "replay";
    m.role = replay.data();
    m.episode_metrics = {};
    m.insert_budget = 300;
    seed("status", "fields-replay", encode_fields(m, kAllOwn));
  }
  {
    cimarl_msg_InsertBudget m{};
    m.run_id = run_id;
    m.fingerprint = e.identity.fingerprint;
    m.budget = 300;
    dds_seeds("insert_budget", m, cimarl_msg_InsertBudget_desc,
              [&](const auto& x) { return dds::validate(x, e.identity); });
  }
  {
    const std::vector<double> metrics = {1.5, 0.25};
    cimarl_msg_WorkerProgress m{};
    m.run_id = run_id;
    m.fingerprint = e.identity.fingerprint;
    m.worker_id = 2;
    m.process_id = 1234;
    m.episodes = 200;
    m.env_steps = 5000;
    m.policy_version = 7;
    m.episode_return = -12.5;
    m.episode_metrics = dds::borrow_sequence(metrics.data(), metrics.size());
    dds_seeds("worker_progress", m, cimarl_msg_WorkerProgress_desc,
              [&](const auto& x) { return dds::validate(x, e.identity, e.n_metrics); });
  }
}

void checkpoint_seeds() {
  for (size_t i = 0; i < kCheckpointAlgorithms.size(); ++i) {
    const config::ExperimentConfig cfg = checkpoint_config(kCheckpointAlgorithms[i]);
    const auto algorithm = make_algorithm(cfg, kCheckpointLayout);
    proto::Checkpoint ckpt;
    ckpt.set_format_version(1);
    ckpt.set_config_text(to_text(cfg));
    ckpt.set_scenario(cfg.scenario());
    ckpt.set_algorithm(cfg.algorithm());
    ckpt.set_episodes(100);
    ckpt.set_env_steps(2500);
    algorithm->save(ckpt.mutable_learner());
    seed("checkpoint", kCheckpointAlgorithms[i],
         std::string(1, static_cast<char>(i)) + encode_checkpoint(ckpt));
  }
}

void snapshot_seeds() {
  const int width = kSnapshotLayout.row_width();
  for (const int rows : {0, 5, 20}) {  // empty, part full, wrapped
    ReplayBuffer buffer(kSnapshotLayout, kSnapshotCapacity);
    std::vector<float> row(static_cast<size_t>(width));
    for (int r = 0; r < rows; ++r) {
      for (int k = 0; k < width; ++k) row[k] = static_cast<float>(r) + 0.125f * k;
      buffer.add(row.data(), 1);
    }
    SequenceState seq;
    seq.gaps = 1;
    seq.workers[0].next_expected = static_cast<uint64_t>(rows);
    seq.workers[3] = WorkerSequence{7, 7, 700, 0, 0, 0, 2};
    const std::string bytes =
        encode_service_snapshot_head(seq, buffer) + std::string(buffer.serialized_rows());
    seed("replay_snapshot", "rows" + std::to_string(rows), bytes);
  }
}

void config_seeds(const std::string& source_dir) {
  for (const char* name : {"maddpg_simple_spread", "launch_cimaddpg_sparse_spread",
                           "cimaddpg_turtlebot3_nav", "maac_sparse_domain"}) {
    seed("config_text", name, read_file(source_dir + "/configs/" + name + ".pbtxt"));
  }
  int i = 0;
  for (const char* a :
       {"train.batch_size=256", "env.fidelity=dynamic", "dds.run_id=a\"b\\c", "seed=7",
        "curiosity.assignment=INDIVIDUAL", "train.gamma=0.9", "curiosity.enabled=false",
        "replay.samples_per_insert=0.5", "env.goal_range=1.25", "network.hidden=32"}) {
    seed("set_override", std::to_string(i++), a);
  }
}

void event_file_seeds() {
  char tmpl[] = "/tmp/cimarl-fuzz-seeds-XXXXXX";
  if (::mkdtemp(tmpl) == nullptr) throw std::runtime_error("mkdtemp failed");
  std::string path;
  {
    EventFileWriter w(tmpl);
    w.add(1, {{"learner/loss", 0.5}, {"episode/return", -3.0}});
    w.add(2, {{"learner/loss", 0.25}});
    w.close();
    path = w.path();
  }
  seed("event_file", "three_records", read_file(path));
  std::filesystem::remove_all(tmpl);
}

// Every field name and enum value of the config, for config_text and set_override (-dict).
void collect_names(const pb::Descriptor* d, const std::string& prefix, std::set<std::string>& out) {
  for (int i = 0; i < d->field_count(); ++i) {
    const pb::FieldDescriptor* f = d->field(i);
    out.insert(f->name());
    out.insert(prefix + f->name());
    if (f->message_type() != nullptr)
      collect_names(f->message_type(), prefix + f->name() + ".", out);
    if (f->enum_type() != nullptr) {
      for (int k = 0; k < f->enum_type()->value_count(); ++k)
        out.insert(f->enum_type()->value(k)->name());
    }
  }
}

void dictionary() {
  std::set<std::string> names;
  collect_names(config::ExperimentConfig::descriptor(), "", names);
  std::string out = "# Config field names and enum values (fuzz_seed_corpus)\n";
  for (const std::string& n : names) out += "\"" + n + "\"\n";
  for (const char* t : {"{", "}", ":", "=", "\"", "inf", "nan", "-", "."})
    out += std::string("\"") + t + "\"\n";
  write_file_atomic(g_out + "/config.dict", out);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 || std::string(argv[1]) == "--help") {
    std::printf(
        "usage: fuzz_seed_corpus OUT_DIR\nWrites OUT_DIR/<target>/seed-* and "
        "OUT_DIR/config.dict.\n");
    return argc == 2 ? 0 : 2;
  }
  g_out = argv[1];
  message_seeds();
  checkpoint_seeds();
  snapshot_seeds();
  config_seeds(CIMARL_SOURCE_DIR);
  event_file_seeds();
  dictionary();
  std::printf("seed corpus written to %s\n", g_out.c_str());
  return 0;
}
