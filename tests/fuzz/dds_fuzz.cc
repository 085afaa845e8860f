#include "tests/fuzz/dds_fuzz.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/q_protocol.h>

namespace cimarl::fuzz {
namespace {

// Identity fields: the experiment's, or read.
template <typename Owned>
void read_identity(FuzzReader& in, uint8_t flags, Owned& out, char*& run_id,
                   uint64_t& fingerprint) {
  const FuzzExperiment& e = fuzz_experiment();
  out.strings.push_back((flags & kOwnIdentity) != 0 ? e.identity.run_id : in.string());
  run_id = out.strings.back().data();
  fingerprint = (flags & kOwnIdentity) != 0 ? e.identity.fingerprint : in.u64();
}

// A sequence of `derived` elements (kDerivedLengths) or of a read length, cut at kMaxSequence;
// elements read one by one; an empty one has a null buffer, as Cyclone delivers it.
template <typename T, typename Seq>
void read_sequence(FuzzReader& in, uint8_t flags, uint64_t derived,
                   std::deque<std::vector<T>>& store, Seq& seq) {
  uint64_t n = (flags & kDerivedLengths) != 0 ? derived : in.u32();
  if (n > kMaxSequence) n = kMaxSequence;
  store.emplace_back(static_cast<size_t>(n));
  std::vector<T>& v = store.back();
  in.read_into(v.data(), v.size() * sizeof(T));  // what the input lacks stays zero
  seq._maximum = seq._length = static_cast<uint32_t>(n);
  seq._buffer = n == 0 ? nullptr : v.data();
  seq._release = false;
}

template <typename Owned>
void read_block(FuzzReader& in, uint8_t flags, Owned& out, cimarl_msg_TransitionBlock& b) {
  const TransitionLayout& l = fuzz_experiment().layout;
  b.count = in.u32();
  b.n_agents = (flags & kOwnShape) != 0 ? static_cast<uint32_t>(l.n_agents) : in.u32();
  b.obs_dim = (flags & kOwnShape) != 0 ? static_cast<uint32_t>(l.obs_dim) : in.u32();
  b.act_dim = (flags & kOwnShape) != 0 ? static_cast<uint32_t>(l.act_dim) : in.u32();
  // The row width of the declared sizes (row format 2, common/transition.h),
  // N * (2 O + A + 3) + 1 (< 2^35 * 2^32: no overflow), then count rows; a product that would
  // overflow is as good as too long (cut anyway).
  const uint64_t width =
      static_cast<uint64_t>(b.n_agents) * (2 * static_cast<uint64_t>(b.obs_dim) + b.act_dim + 3) +
      1;
  const uint64_t derived =
      width > UINT64_MAX / (b.count == 0 ? 1 : b.count) ? UINT64_MAX : width * b.count;
  read_sequence(in, flags, derived, out.floats, b.rows);
}

// Writer side of the above, for seeds.
void write_identity(FuzzWriter& w, uint8_t flags, const char* run_id, uint64_t fingerprint) {
  if ((flags & kOwnIdentity) != 0) return;
  w.string(run_id).u64(fingerprint);
}
template <typename Seq>
void write_sequence(FuzzWriter& w, uint8_t flags, const Seq& seq) {
  if ((flags & kDerivedLengths) == 0) w.u32(seq._length);
  for (uint32_t i = 0; i < seq._length; ++i) w.put(seq._buffer[i]);
}
void write_block(FuzzWriter& w, uint8_t flags, const cimarl_msg_TransitionBlock& b) {
  w.u32(b.count);
  if ((flags & kOwnShape) == 0) w.u32(b.n_agents).u32(b.obs_dim).u32(b.act_dim);
  write_sequence(w, flags, b.rows);
}

}  // namespace

const FuzzExperiment& fuzz_experiment() {
  static const FuzzExperiment e = [] {
    FuzzExperiment x;
    const dds::ExperimentDescription d{"simple_spread", 3, 18, 5, "maddpg"};
    x.identity = dds::make_run_identity("fuzz-run", d);
    x.layout = {3, 18, 5};
    x.batch_size = 4;
    x.num_params = 64;
    x.n_metrics = 2;
    return x;
  }();
  return e;
}

void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_TransitionBatch>& out) {
  const uint8_t flags = in.u8();
  cimarl_msg_TransitionBatch& m = out.msg;
  read_identity(in, flags, out, m.run_id, m.fingerprint);
  m.worker_id = in.u32();
  m.sequence_number = in.u64();
  m.policy_version = in.u64();
  read_block(in, flags, out, m.transitions);
}

void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_SampleBatch>& out) {
  const uint8_t flags = in.u8();
  cimarl_msg_SampleBatch& m = out.msg;
  read_identity(in, flags, out, m.run_id, m.fingerprint);
  m.request_id = in.u64();
  m.learner_id = in.u32();
  m.batch_index = in.u32();
  m.replay_size = in.u64();
  read_block(in, flags, out, m.transitions);
}

void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_SampleRequest>& out) {
  const uint8_t flags = in.u8();
  cimarl_msg_SampleRequest& m = out.msg;
  read_identity(in, flags, out, m.run_id, m.fingerprint);
  m.request_id = in.u64();
  m.learner_id = in.u32();
  m.batch_size = in.u32();
  m.n_batches = in.u32();
}

void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_PolicyWeights>& out) {
  const uint8_t flags = in.u8();
  cimarl_msg_PolicyWeights& m = out.msg;
  read_identity(in, flags, out, m.run_id, m.fingerprint);
  m.version = in.u64();
  m.num_params = in.u32();
  if ((flags & kOwnChecksum) == 0) m.checksum = in.u32();
  read_sequence(in, flags, m.num_params, out.floats, m.params);
  if ((flags & kOwnChecksum) != 0)
    m.checksum = dds::params_checksum(m.params._buffer, m.params._length);
}

void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_Status>& out) {
  const uint8_t flags = in.u8();
  cimarl_msg_Status& m = out.msg;
  read_identity(in, flags, out, m.run_id, m.fingerprint);
  if ((flags & kNullStrings) == 0) {
    out.strings.push_back(in.string());
    m.experiment = out.strings.back().data();
    out.strings.push_back(in.string());
    m.role = out.strings.back().data();
  }
  m.instance_id = in.u64();
  m.process_id = in.get<int32_t>();
  m.timestamp_ns = in.get<int64_t>();
  for (uint64_t* c : {&m.env_steps, &m.episodes, &m.transitions_published, &m.transitions_stored,
                      &m.transition_gaps, &m.samples_served, &m.updates, &m.policy_version,
                      &m.queue_depth, &m.write_timeouts}) {
    *c = in.u64();
  }
  m.episode_return = in.f64();
  read_sequence(in, flags, fuzz_experiment().n_metrics, out.doubles, m.episode_metrics);
  for (uint64_t* c : {&m.dropped_foreign_run, &m.dropped_fingerprint_mismatch, &m.dropped_bad_size,
                      &m.dropped_non_finite, &m.dropped_bad_checksum, &m.replay_size,
                      &m.insert_budget, &m.policy_lag_p50, &m.policy_lag_p90, &m.policy_lag_max}) {
    *c = in.u64();
  }
  m.wait_fraction = in.f64();
  m.dropped_out_of_range = in.u64();
  m.dropped_over_limit = in.u64();
  m.dropped_older_wire = in.u64();
}

void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_InsertBudget>& out) {
  const uint8_t flags = in.u8();
  cimarl_msg_InsertBudget& m = out.msg;
  read_identity(in, flags, out, m.run_id, m.fingerprint);
  m.instance_id = in.u64();
  m.budget = in.u64();
}

void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_WorkerProgress>& out) {
  const uint8_t flags = in.u8();
  cimarl_msg_WorkerProgress& m = out.msg;
  read_identity(in, flags, out, m.run_id, m.fingerprint);
  m.worker_id = in.u32();
  m.process_id = in.get<int32_t>();
  m.episodes = in.u64();
  m.env_steps = in.u64();
  m.policy_version = in.u64();
  m.episode_return = in.f64();
  read_sequence(in, flags, fuzz_experiment().n_metrics, out.doubles, m.episode_metrics);
}

std::string encode_fields(const cimarl_msg_TransitionBatch& m, uint8_t flags) {
  FuzzWriter w;
  w.u8(kModeFields).u8(flags);
  write_identity(w, flags, m.run_id, m.fingerprint);
  w.u32(m.worker_id).u64(m.sequence_number).u64(m.policy_version);
  write_block(w, flags, m.transitions);
  return w.bytes();
}

std::string encode_fields(const cimarl_msg_SampleBatch& m, uint8_t flags) {
  FuzzWriter w;
  w.u8(kModeFields).u8(flags);
  write_identity(w, flags, m.run_id, m.fingerprint);
  w.u64(m.request_id).u32(m.learner_id).u32(m.batch_index).u64(m.replay_size);
  write_block(w, flags, m.transitions);
  return w.bytes();
}

std::string encode_fields(const cimarl_msg_SampleRequest& m, uint8_t flags) {
  FuzzWriter w;
  w.u8(kModeFields).u8(flags);
  write_identity(w, flags, m.run_id, m.fingerprint);
  w.u64(m.request_id).u32(m.learner_id).u32(m.batch_size).u32(m.n_batches);
  return w.bytes();
}

std::string encode_fields(const cimarl_msg_PolicyWeights& m, uint8_t flags) {
  FuzzWriter w;
  w.u8(kModeFields).u8(flags);
  write_identity(w, flags, m.run_id, m.fingerprint);
  w.u64(m.version).u32(m.num_params);
  if ((flags & kOwnChecksum) == 0) w.u32(m.checksum);
  write_sequence(w, flags, m.params);
  return w.bytes();
}

std::string encode_fields(const cimarl_msg_Status& m, uint8_t flags) {
  FuzzWriter w;
  w.u8(kModeFields).u8(flags);
  write_identity(w, flags, m.run_id, m.fingerprint);
  if ((flags & kNullStrings) == 0) w.string(m.experiment).string(m.role);
  w.u64(m.instance_id).put<int32_t>(m.process_id).put<int64_t>(m.timestamp_ns);
  for (uint64_t c :
       {m.env_steps, m.episodes, m.transitions_published, m.transitions_stored, m.transition_gaps,
        m.samples_served, m.updates, m.policy_version, m.queue_depth, m.write_timeouts}) {
    w.u64(c);
  }
  w.f64(m.episode_return);
  write_sequence(w, flags, m.episode_metrics);
  for (uint64_t c : {m.dropped_foreign_run, m.dropped_fingerprint_mismatch, m.dropped_bad_size,
                     m.dropped_non_finite, m.dropped_bad_checksum, m.replay_size, m.insert_budget,
                     m.policy_lag_p50, m.policy_lag_p90, m.policy_lag_max}) {
    w.u64(c);
  }
  w.f64(m.wait_fraction).u64(m.dropped_out_of_range).u64(m.dropped_over_limit);
  w.u64(m.dropped_older_wire);
  return w.bytes();
}

std::string encode_fields(const cimarl_msg_InsertBudget& m, uint8_t flags) {
  FuzzWriter w;
  w.u8(kModeFields).u8(flags);
  write_identity(w, flags, m.run_id, m.fingerprint);
  w.u64(m.instance_id).u64(m.budget);
  return w.bytes();
}

std::string encode_fields(const cimarl_msg_WorkerProgress& m, uint8_t flags) {
  FuzzWriter w;
  w.u8(kModeFields).u8(flags);
  write_identity(w, flags, m.run_id, m.fingerprint);
  w.u32(m.worker_id).put<int32_t>(m.process_id).u64(m.episodes).u64(m.env_steps);
  w.u64(m.policy_version).f64(m.episode_return);
  write_sequence(w, flags, m.episode_metrics);
  return w.bytes();
}

CdrSample decode_cdr(const uint8_t* data, size_t size, bool byte_swapped,
                     const dds_topic_descriptor_t& desc) {
  if (size > UINT32_MAX) return CdrSample(nullptr, SampleDeleter{&desc});
  // Cyclone normalises in place (byte swaps) and reads 4-byte aligned data: an aligned copy.
  std::vector<uint64_t> aligned((size + 7) / 8 + 1);  // never empty: data() is not null
  if (size > 0) std::memcpy(aligned.data(), data, size);
  char* bytes = reinterpret_cast<char*>(aligned.data());
  uint32_t offset = 0;
  if (dds_stream_normalize_data(bytes, &offset, static_cast<uint32_t>(size), byte_swapped,
                                CDR_ENC_VERSION_1, desc.m_ops) == nullptr) {
    return CdrSample(nullptr, SampleDeleter{&desc});
  }
  CdrSample sample(dds_alloc(desc.m_size), SampleDeleter{&desc});
  dds_istream_t is;
  dds_istream_init(&is, static_cast<uint32_t>(size), bytes, CDR_ENC_VERSION_1);
  dds_stream_read(&is, static_cast<char*>(sample.get()), desc.m_ops);
  dds_istream_fini(&is);
  return sample;
}

std::string encode_cdr(const void* sample, const dds_topic_descriptor_t& desc) {
  dds_ostream_t os;
  dds_ostream_init(&os, 0, CDR_ENC_VERSION_1);
  dds_stream_write(&os, static_cast<const char*>(sample), desc.m_ops);
  std::string out(reinterpret_cast<const char*>(os.m_buffer), os.m_index);
  dds_ostream_fini(&os);
  return std::string(1, static_cast<char>(kModeCdr)) + out;
}

void check_accepted_block(const cimarl_msg_TransitionBlock& b, const TransitionLayout& layout) {
  CIMARL_FUZZ_CHECK(b.n_agents == static_cast<uint32_t>(layout.n_agents) &&
                    b.obs_dim == static_cast<uint32_t>(layout.obs_dim) &&
                    b.act_dim == static_cast<uint32_t>(layout.act_dim));
  const size_t width = static_cast<size_t>(layout.row_width());
  CIMARL_FUZZ_CHECK(b.rows._length == static_cast<uint64_t>(b.count) * width);
  CIMARL_FUZZ_CHECK(dds::all_finite(b.rows._buffer, b.rows._length));
  for (size_t i = 0; i < b.count; ++i) {  // done, frozen and terminal: flags
    for (size_t k = static_cast<size_t>(layout.done_offset()); k < width; ++k) {
      const float t = b.rows._buffer[i * width + k];
      CIMARL_FUZZ_CHECK(t == 0.0f || t == 1.0f);
    }
  }
}

bool same_rows(const float* a, const float* b, size_t n, const TransitionLayout& layout) {
  return n == 0 ||
         std::memcmp(a, b, n * static_cast<size_t>(layout.row_width()) * sizeof(float)) == 0;
}

}  // namespace cimarl::fuzz
