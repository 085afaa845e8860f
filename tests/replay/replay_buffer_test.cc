#include "replay/replay_buffer.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <set>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/checksum.h"

namespace cimarl {
namespace {

const TransitionLayout kLayout{2, 3, 5};  // row width 2*3 + 2*5 + 2 + 2*3 + 2 + 2 + 1 = 29

std::vector<float> rows_from(int first, int count) {
  std::vector<float> rows(static_cast<size_t>(count) * kLayout.row_width());
  for (int i = 0; i < count; ++i) {
    for (int k = 0; k < kLayout.row_width(); ++k) {
      rows[i * kLayout.row_width() + k] = first + i + 0.001f * k;
    }
  }
  return rows;
}

TEST(TransitionLayout, OffsetsFollowTheDocumentedOrder) {
  EXPECT_EQ(kLayout.row_width(), 29);
  EXPECT_EQ(kLayout.obs_offset(1), 3);
  EXPECT_EQ(kLayout.act_offset(0), 6);
  EXPECT_EQ(kLayout.act_offset(1), 11);
  EXPECT_EQ(kLayout.reward_offset(1), 17);
  EXPECT_EQ(kLayout.next_obs_offset(0), 18);
  EXPECT_EQ(kLayout.done_offset(0), 24);
  EXPECT_EQ(kLayout.done_offset(1), 25);
  EXPECT_EQ(kLayout.frozen_offset(0), 26);
  EXPECT_EQ(kLayout.frozen_offset(1), 27);
  EXPECT_EQ(kLayout.terminal_offset(), 28);
  EXPECT_EQ(kLayout.legacy_row_width(), 25);  // format 1: no done/frozen
}

// A snapshot of the row format before per-agent episode ends is refused by name, not read as
// rows of another width.
TEST(ReplayBuffer, SnapshotOfTheOlderRowFormatIsRefusedByName) {
  ReplayBuffer rb(kLayout, 10);
  rb.add(rows_from(1, 3).data(), 3);
  std::string bytes = rb.serialize();
  bytes[7] = '1';  // the magic of format 1, "CIMACRP1"
  ReplayBuffer back(kLayout, 10);
  try {
    back.restore(bytes, "old.snapshot");
    FAIL() << "restored a format-1 snapshot";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("old.snapshot: replay snapshot of row format 1"),
              std::string::npos)
        << e.what();
  }
}

TEST(ReplayBuffer, WrapsAroundKeepingTheNewest) {
  ReplayBuffer rb(kLayout, 10);
  auto a = rows_from(0, 7);
  rb.add(a.data(), 7);
  EXPECT_EQ(rb.size(), 7);
  auto b = rows_from(7, 6);  // 13 added: 0..2 overwritten by 10..12
  rb.add(b.data(), 6);
  EXPECT_EQ(rb.size(), 10);
  EXPECT_EQ(rb.total_added(), 13);
  std::set<int> held;
  for (int i = 0; i < 10; ++i) held.insert(static_cast<int>(rb.row(i)[0]));
  EXPECT_EQ(held, (std::set<int>{3, 4, 5, 6, 7, 8, 9, 10, 11, 12}));
  EXPECT_EQ(rb.row(0)[0], 10.0f);  // slot 0 holds the 11th transition
  EXPECT_FLOAT_EQ(rb.row(0)[24], 10.024f);
  // An add larger than the capacity keeps only the last `capacity` rows.
  auto c = rows_from(100, 25);
  rb.add(c.data(), 25);
  held.clear();
  for (int i = 0; i < 10; ++i) held.insert(static_cast<int>(rb.row(i)[0]));
  EXPECT_EQ(*held.begin(), 115);
  EXPECT_EQ(*held.rbegin(), 124);
}

TEST(ReplayBuffer, HugePageAlignedFromTwoMebibytesOnCacheLineAlignedBelow) {
  const auto address = [](const ReplayBuffer& b) {
    return reinterpret_cast<std::uintptr_t>(b.row(0));
  };
  const int64_t rows_in_2mib = (int64_t{2} << 20) / (kLayout.row_width() * 4);
  const ReplayBuffer large(kLayout, rows_in_2mib + 1);
  EXPECT_EQ(address(large) % (std::uintptr_t{2} << 20), 0u);
  const ReplayBuffer small(kLayout, 16);  // 1600 bytes: not a page of its own
  EXPECT_EQ(address(small) % 64, 0u);
}

TEST(ReplayBuffer, AppendWritesInPlaceInTwoPiecesWhenTheRingWraps) {
  ReplayBuffer rb(kLayout, 10);
  const auto all = rows_from(0, 13);
  const size_t width = kLayout.row_width();
  std::vector<std::pair<int64_t, int64_t>> pieces;
  auto write = [&](int64_t offset) {
    return [&, offset](float* dst, int64_t first, int64_t n) {
      pieces.emplace_back(first, n);
      std::copy_n(all.data() + (offset + first) * width, n * width, dst);
    };
  };
  rb.append(7, write(0));
  rb.append(6, write(7));  // 3 rows to the end of the ring, 3 at its start
  ASSERT_EQ(pieces.size(), 3u);
  EXPECT_EQ(pieces[1], std::make_pair(int64_t{0}, int64_t{3}));
  EXPECT_EQ(pieces[2], std::make_pair(int64_t{3}, int64_t{3}));
  EXPECT_EQ(rb.size(), 10);
  EXPECT_EQ(rb.total_added(), 13);
  // Slot k holds transition k (k >= 3) or k + 10 (k < 3), exactly as add() would.
  for (int k = 0; k < 10; ++k) {
    const int expected = k < 3 ? k + 10 : k;
    EXPECT_FLOAT_EQ(rb.row(k)[0], static_cast<float>(expected)) << k;
    EXPECT_FLOAT_EQ(rb.row(k)[24], expected + 0.024f) << k;
  }
}

TEST(ReplayBuffer, SamplesUniformlyWithReplacementFromTheFilledPart) {
  ReplayBuffer rb(kLayout, 100);
  auto a = rows_from(0, 20);
  rb.add(a.data(), 20);
  Rng rng(3);
  std::vector<int64_t> idx(20000);
  rb.sample_indices(rng, 20000, idx.data());
  std::vector<int> counts(20, 0);
  for (int64_t i : idx) {
    ASSERT_GE(i, 0);
    ASSERT_LT(i, 20);
    ++counts[i];
  }
  for (int c : counts) EXPECT_NEAR(c, 1000, 150);
  std::vector<float> out(3 * kLayout.row_width());
  const int64_t pick[3] = {5, 5, 19};  // with replacement: repeats allowed
  rb.gather(pick, 3, out.data());
  EXPECT_EQ(out[0], 5.0f);
  EXPECT_EQ(out[kLayout.row_width()], 5.0f);
  EXPECT_EQ(out[2 * kLayout.row_width()], 19.0f);
}

TEST(ReplayBuffer, SnapshotRoundTripAndRefusals) {
  ReplayBuffer rb(kLayout, 10);
  auto a = rows_from(0, 13);
  rb.add(a.data(), 13);
  const std::string snap = rb.serialize();
  ReplayBuffer back(kLayout, 10);
  back.restore(snap, "snap");
  EXPECT_EQ(back.size(), 10);
  EXPECT_EQ(back.total_added(), 13);
  for (int i = 0; i < 10; ++i) {
    for (int k = 0; k < kLayout.row_width(); ++k) ASSERT_EQ(back.row(i)[k], rb.row(i)[k]);
  }
  auto expect_refused = [&](const std::string& bytes, const std::string& words) {
    ReplayBuffer t(kLayout, 10);
    try {
      t.restore(bytes, "x.snapshot");
      FAIL() << "accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("x.snapshot"), std::string::npos) << e.what();
    }
  };
  expect_refused(snap.substr(0, snap.size() - 4), "truncated");
  std::string bad = snap;
  bad[bad.size() - 3] ^= 0x40;
  expect_refused(bad, "corrupted");
  expect_refused(snap.substr(0, 10), "truncated");
  ReplayBuffer other(TransitionLayout{3, 3, 5}, 10);
  try {
    other.restore(snap, "y");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("layout"), std::string::npos);
  }
}

}  // namespace
}  // namespace cimarl

namespace cimarl {
namespace {

// The snapshot header as replay_buffer.cc writes it, to make files that no buffer writes.
struct Header {
  uint64_t magic;
  int32_t n_agents, obs_dim, act_dim, width;
  int64_t capacity, size, next, total_added;
  uint32_t crc, header_crc;
};

std::string with_counters(std::string snap, int64_t total_added, int64_t next) {
  Header h;
  std::memcpy(&h, snap.data(), sizeof(h));
  h.total_added = total_added;
  h.next = next;
  h.header_crc = crc32c(&h, offsetof(Header, header_crc));
  std::memcpy(snap.data(), &h, sizeof(h));
  return snap;
}

// Found by tests/fuzz/replay_snapshot: a header (checksummed) claiming fewer transitions ever
// added than it holds was restored, and replay took its count as transitions_stored.
TEST(ReplayBuffer, SnapshotWithFewerAddedThanHeldIsRefused) {
  ReplayBuffer rb(kLayout, 10);
  const auto a = rows_from(0, 4);
  rb.add(a.data(), 4);
  ReplayBuffer back(kLayout, 10);
  back.restore(with_counters(rb.serialize(), 4, 4), "same");
  EXPECT_EQ(back.total_added(), 4);
  for (const int64_t bad : {int64_t{3}, int64_t{-1}}) {
    try {
      back.restore(with_counters(rb.serialize(), bad, 4), "x.snapshot");
      FAIL() << "accepted total_added " << bad;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("x.snapshot"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("below size 4"), std::string::npos) << e.what();
    }
  }
}

// A ring that is not full goes on at row `size`: a snapshot saying otherwise (checksummed)
// would have the next rows overwrite held ones while rows never written count as held.
TEST(ReplayBuffer, SnapshotOfAPartFullRingWithAnotherNextIsRefused) {
  ReplayBuffer rb(kLayout, 10);
  const auto a = rows_from(0, 4);
  rb.add(a.data(), 4);
  ReplayBuffer back(kLayout, 10);
  for (const int64_t bad : {int64_t{0}, int64_t{3}, int64_t{9}}) {
    try {
      back.restore(with_counters(rb.serialize(), 4, bad), "x.snapshot");
      FAIL() << "accepted next " << bad;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("not full"), std::string::npos) << e.what();
    }
  }
  ReplayBuffer full(kLayout, 10);  // a full ring may go on anywhere
  const auto b = rows_from(0, 13);
  full.add(b.data(), 13);
  back.restore(with_counters(full.serialize(), 13, 7), "full");
  EXPECT_EQ(back.size(), 10);
}

}  // namespace
}  // namespace cimarl
