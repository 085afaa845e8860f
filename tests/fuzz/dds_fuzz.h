// What the DDS fuzz targets share: the experiment they play (identity, shapes), messages built
// from fuzz bytes the way Cyclone hands them to a reader (exact-size buffers, null when empty,
// NUL-terminated strings), and Cyclone's own CDR decoding of our types.
//
// Input: first byte bit 0 chooses the decoder:
//   0: fields (FuzzReader), after a flags byte (kOwnIdentity ...): the C struct directly;
//   1: CDR (XCDR1, bit 1 = byte-swapped): the rest is the serialised sample that Cyclone
//      normalises (dds_stream_normalize_data) and reads (dds_stream_read) as it does on receipt.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <dds/dds.h>

#include "common/dds/messages.h"
#include "common/dds/validation.h"
#include "common/transition.h"
#include "idl/cimarl.h"
#include "tests/fuzz/fuzz_input.h"

namespace cimarl::fuzz {

// The experiment on the receiving side.
struct FuzzExperiment {
  dds::RunIdentity identity;
  TransitionLayout layout;
  uint32_t batch_size = 0;  // what the learner asked for
  uint32_t num_params = 0;  // the worker's actor parameter block
  uint32_t n_metrics = 0;   // the scenario's metric names
};
const FuzzExperiment& fuzz_experiment();

// Flags of the fields decoder.
enum FieldFlags : uint8_t {
  kOwnIdentity = 1,     // run id and fingerprint of the experiment (else read)
  kOwnShape = 2,        // declared sizes of the experiment (else read)
  kDerivedLengths = 4,  // sequence lengths the declared sizes imply (else read)
  kOwnChecksum = 8,     // PolicyWeights.checksum computed (else read)
  kNullStrings = 16,    // Status role and experiment null (Cyclone never does this)
};
constexpr uint8_t kModeFields = 0, kModeCdr = 1, kCdrByteSwapped = 2;
// Longest sequence a fields input makes (floats or doubles); a longer one is cut to this,
// more than an input of libFuzzer's default 4096 bytes can fill.
constexpr uint32_t kMaxSequence = 4096;

// A message built from fields, owning what its pointers point at (deques: what is added
// later never moves what the message already points at).
template <typename Msg>
struct OwnedMessage {
  Msg msg{};
  std::deque<std::string> strings;
  std::deque<std::vector<float>> floats;
  std::deque<std::vector<double>> doubles;
};

void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_TransitionBatch>& out);
void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_SampleBatch>& out);
void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_SampleRequest>& out);
void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_PolicyWeights>& out);
void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_Status>& out);
void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_InsertBudget>& out);
void read_fields(FuzzReader& in, OwnedMessage<cimarl_msg_WorkerProgress>& out);

// The fields input of a valid message (the seed generator's): `flags` as read_fields takes them.
std::string encode_fields(const cimarl_msg_TransitionBatch& msg, uint8_t flags);
std::string encode_fields(const cimarl_msg_SampleBatch& msg, uint8_t flags);
std::string encode_fields(const cimarl_msg_SampleRequest& msg, uint8_t flags);
std::string encode_fields(const cimarl_msg_PolicyWeights& msg, uint8_t flags);
std::string encode_fields(const cimarl_msg_Status& msg, uint8_t flags);
std::string encode_fields(const cimarl_msg_InsertBudget& msg, uint8_t flags);
std::string encode_fields(const cimarl_msg_WorkerProgress& msg, uint8_t flags);

// A sample Cyclone decoded from CDR (freed with dds_sample_free), or null if it refused it.
struct SampleDeleter {
  const dds_topic_descriptor_t* desc;
  void operator()(void* p) const { dds_sample_free(p, desc, DDS_FREE_ALL); }
};
using CdrSample = std::unique_ptr<void, SampleDeleter>;
CdrSample decode_cdr(const uint8_t* data, size_t size, bool byte_swapped,
                     const dds_topic_descriptor_t& desc);

// Serialises `sample` as Cyclone's writer does (XCDR1, native byte order): CDR seeds.
std::string encode_cdr(const void* sample, const dds_topic_descriptor_t& desc);

// Runs `accept` on the message of one fuzz input, decoded either way.
template <typename Msg, typename Accept>
void with_message(const uint8_t* data, size_t size, const dds_topic_descriptor_t& desc,
                  Accept accept) {
  if (size == 0) return;
  const uint8_t mode = data[0];
  if ((mode & 1) == kModeCdr) {
    const CdrSample sample = decode_cdr(data + 1, size - 1, (mode & kCdrByteSwapped) != 0, desc);
    if (sample) accept(*static_cast<const Msg*>(sample.get()));
    return;
  }
  FuzzReader in(data + 1, size - 1);
  OwnedMessage<Msg> owned;
  read_fields(in, owned);
  accept(owned.msg);
}

// What every accepted block must satisfy: the experiment's shape, count rows of its width,
// every float finite, every terminal entry 0 or 1.
void check_accepted_block(const cimarl_msg_TransitionBlock& block, const TransitionLayout& layout);
// True if `n` rows at `a` and `b` are the same bytes.
bool same_rows(const float* a, const float* b, size_t n, const TransitionLayout& layout);

}  // namespace cimarl::fuzz
