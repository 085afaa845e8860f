// The replay service's snapshot file: what is written reads back, and damage is refused with
// the file named.
#include "replay/service_snapshot.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace cimarl {
namespace {

const TransitionLayout kLayout{2, 3, 2};

std::string snapshot_of(int rows, const SequenceState& seq, int64_t capacity = 8) {
  ReplayBuffer buffer(kLayout, capacity);
  std::vector<float> row(kLayout.row_width());
  for (int r = 0; r < rows; ++r) {
    for (size_t k = 0; k < row.size(); ++k) row[k] = r + 0.01f * k;
    buffer.add(row.data(), 1);
  }
  return encode_service_snapshot_head(seq, buffer) + std::string(buffer.serialized_rows());
}

void expect_refused(const std::string& bytes, const std::string& words) {
  try {
    decode_service_snapshot(bytes, kLayout, 8, "run/replay_service.snapshot");
    FAIL() << "accepted; expected: " << words;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("run/replay_service.snapshot"), std::string::npos)
        << e.what();
  }
}

TEST(ServiceSnapshot, RoundTripKeepsSequencesAndRows) {
  SequenceState seq;
  seq.gaps = 3;
  seq.repeats = 1;
  seq.restarts = 2;
  seq.workers[0].next_expected = 10;
  seq.workers[7] = WorkerSequence{4, 5, 500, 1, 0, 1, 9};
  const std::string bytes = snapshot_of(5, seq);
  const ServiceSnapshot back = decode_service_snapshot(bytes, kLayout, 8, "f");
  EXPECT_EQ(back.sequences.gaps, 3u);
  EXPECT_EQ(back.sequences.repeats, 1u);
  EXPECT_EQ(back.sequences.restarts, 2u);
  ASSERT_EQ(back.sequences.workers.size(), 2u);
  EXPECT_EQ(back.sequences.workers.at(0).next_expected, 10u);
  const WorkerSequence& w = back.sequences.workers.at(7);
  EXPECT_EQ(w.next_expected, 4u);
  EXPECT_EQ(w.batches, 5u);
  EXPECT_EQ(w.transitions, 500u);
  EXPECT_EQ(w.gaps, 1u);
  EXPECT_EQ(w.restarts, 1u);
  EXPECT_EQ(w.policy_version, 9u);
  // The head alone (no rows) is enough for the counters.
  const ServiceSnapshotHead head = decode_service_snapshot_head(
      bytes.substr(0, bytes.size() - 5 * kLayout.row_width() * 4), "f");
  EXPECT_EQ(head.buffer.total_added, 5);
  EXPECT_EQ(head.sequences.workers.at(7).transitions, 500u);
  EXPECT_EQ(back.buffer.size(), 5);
  EXPECT_EQ(back.buffer.total_added(), 5);
  EXPECT_FLOAT_EQ(back.buffer.row(4)[1], 4.01f);
}

TEST(ServiceSnapshot, DamageIsRefusedNamingTheFile) {
  SequenceState seq;
  seq.workers[1].next_expected = 2;
  const std::string good = snapshot_of(3, seq);
  expect_refused(good.substr(0, 6), "not a replay service snapshot");
  expect_refused("CIMRSVC2" + good.substr(8), "not a replay service snapshot");
  expect_refused(good.substr(0, 20), "truncated");
  std::string bad_state = good;
  bad_state[12 + 3] ^= 1;  // a byte of the gap count
  expect_refused(bad_state, "state corrupted");
  expect_refused(good.substr(0, good.size() - 1), "truncated");
}

}  // namespace
}  // namespace cimarl
