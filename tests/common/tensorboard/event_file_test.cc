// The event-file writer and reader together: a round trip through the writer thread, the
// file name, reading while the writer is still open (what a crash leaves), truncation and
// corruption found by the reader.
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>

#include <chrono>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

#include "common/files.h"
#include "common/proto/tensorboard_event.pb.h"
#include "common/tensorboard/event_reader.h"
#include "common/tensorboard/event_writer.h"
#include "common/tensorboard/tags.h"

namespace cimarl {
namespace {

class EventFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (std::filesystem::temp_directory_path() /
            ("cimarl_tb_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  // Three events of two scalars each at steps 100, 200, 300.
  std::string write_three() {
    EventFileWriter w(dir_ + "/tb/train");
    for (int k = 1; k <= 3; ++k) {
      EXPECT_TRUE(w.add(100 * k, {{"train/return", -1.5 * k}, {"system/env_steps_per_s", 1e6}}));
    }
    w.close();
    return w.path();
  }
  std::string dir_;
};

TEST_F(EventFile, RoundTripThroughTheWriterThread) {
  const std::string path = write_three();
  const std::string name = std::filesystem::path(path).filename().string();
  EXPECT_EQ(name.rfind("events.out.tfevents.", 0), 0u) << name;
  EXPECT_NE(name.find("." + std::to_string(::getpid()) + ".cimarl"), std::string::npos) << name;
  EXPECT_EQ(list_event_files(dir_ + "/tb/train"), std::vector<std::string>{path});

  const EventFileContents c = read_event_file(path);
  EXPECT_EQ(c.status, tfrecord::ScanStatus::kComplete) << c.problem;
  EXPECT_EQ(c.file_version, "brain.Event:2");
  EXPECT_EQ(c.records, 4);
  ASSERT_EQ(c.scalars.size(), 6u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(c.scalars[2 * k].step, 100 * (k + 1));
    EXPECT_EQ(c.scalars[2 * k].tag, "train/return");
    EXPECT_FLOAT_EQ(c.scalars[2 * k].value, -1.5f * (k + 1));
    EXPECT_EQ(c.scalars[2 * k + 1].tag, "system/env_steps_per_s");
    EXPECT_FLOAT_EQ(c.scalars[2 * k + 1].value, 1e6f);
    EXPECT_GT(c.scalars[2 * k].wall_time, 1.6e9);  // Unix seconds
  }
}

TEST_F(EventFile, FirstRecordIsTheFileVersionEvent) {
  const std::string bytes = read_file(write_three());
  const tfrecord::RecordScan scan = tfrecord::scan_records(bytes);
  ASSERT_GE(scan.payloads.size(), 1u);
  tensorboard::Event first;
  ASSERT_TRUE(
      first.ParseFromArray(scan.payloads[0].data(), static_cast<int>(scan.payloads[0].size())));
  EXPECT_EQ(first.file_version(), "brain.Event:2");
  EXPECT_FALSE(first.has_summary());
}

TEST_F(EventFile, FlushedEventsAreReadableBeforeClose) {
  EventFileWriter w(dir_);
  w.add(7, {{"train/return", 1.0}});
  w.flush();
  EventFileContents c;
  for (int i = 0; i < 200 && c.scalars.empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    c = read_event_file(w.path());
  }
  EXPECT_EQ(c.status, tfrecord::ScanStatus::kComplete) << c.problem;
  ASSERT_EQ(c.scalars.size(), 1u);
  EXPECT_EQ(c.scalars[0].step, 7);
}

TEST_F(EventFile, TruncatedFileIsReadUpToTheLastCompleteRecord) {
  const std::string bytes = read_file(write_three());
  const EventFileContents c = parse_event_file(bytes.substr(0, bytes.size() - 3), "f");
  EXPECT_EQ(c.status, tfrecord::ScanStatus::kTruncatedTail);
  EXPECT_EQ(c.records, 3);
  ASSERT_EQ(c.scalars.size(), 4u);
  EXPECT_EQ(c.scalars.back().step, 200);
  EXPECT_NE(c.problem.find("f: record 3 at byte"), std::string::npos) << c.problem;
}

TEST_F(EventFile, FlippedByteInTheMiddleIsCorruption) {
  std::string bytes = read_file(write_three());
  const size_t at = bytes.size() / 2;
  bytes[at] = static_cast<char>(bytes[at] ^ 0x01);
  const EventFileContents c = parse_event_file(bytes, "f");
  EXPECT_EQ(c.status, tfrecord::ScanStatus::kCorrupt);
  EXPECT_LT(c.records, 4);
  EXPECT_NE(c.problem.find("CRC mismatch"), std::string::npos) << c.problem;
}

TEST_F(EventFile, FullQueueDropsInsteadOfBlocking) {
  EventFileWriter w(dir_, /*queue_capacity=*/0);
  EXPECT_FALSE(w.add(1, {{"train/return", 1.0}}));
  EXPECT_EQ(w.dropped(), 1u);
}

TEST(Tags, MetricsGoUnderTheirGroup) {
  EXPECT_EQ(metric_tag("agent0/critic_loss"), "train/agent0/critic_loss");
  EXPECT_EQ(metric_tag("intrinsic/global_raw"), "explore/global_raw");
  EXPECT_EQ(metric_tag("intrinsic/gcam_entropy"), "explore/gcam_entropy");
  EXPECT_EQ(metric_tag("eval/coverage"), "eval/coverage");
}

// A write error (here a file size limit with SIGXFSZ ignored) is not only counted: check()
// throws naming the file, so a caller stops the run instead of exiting 0 with lost events.
// In a child: events past a 4 KiB file size limit, then check(); exits 3 with its message.
void write_past_a_size_limit(const std::string& dir) {
  std::signal(SIGXFSZ, SIG_IGN);
  EventFileWriter w(dir);
  const rlimit limit{4096, 4096};
  setrlimit(RLIMIT_FSIZE, &limit);
  for (int k = 0; k < 200; ++k) w.add(k, {{"train/return", 1.0 * k}, {"x/y", 2.0}});
  w.close();
  try {
    w.check();
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    std::_Exit(3);
  }
  std::_Exit(0);
}

TEST_F(EventFile, AWriteErrorIsReportedByCheckNamingTheFile) {
  EXPECT_EXIT(write_past_a_size_limit(dir_ + "/tb/train"), ::testing::ExitedWithCode(3),
              "tb/train/events.out.tfevents.*failed: File too large");
}

TEST_F(EventFile, NoWriteErrorNoThrow) {
  EventFileWriter w(dir_ + "/tb/train");
  w.add(1, {{"train/return", 1.0}});
  w.close();
  EXPECT_NO_THROW(w.check());
}

}  // namespace
}  // namespace cimarl
