// metrics.csv: a row is written whole or not at all; a write error (file size limit, disk
// full) stops the writer with the file named, and a link planted at the name is refused.
#include "learner/metrics_csv.h"

#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "common/files.h"

namespace cimarl {
namespace {

namespace fs = std::filesystem;

class MetricsCsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        (fs::temp_directory_path() / ("cimarl_metrics_csv_" + std::to_string(::getpid()))).string();
    fs::remove_all(dir_);
    make_dirs(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_;
};

const EpisodeSummary kRow{100, 2500, 7, 1.5, -3.25, {0.5}};
const std::vector<Metric> kColumns = {{"loss/critic", 0.125}};

TEST_F(MetricsCsvTest, WritesAHeaderOnceAndAppendsRows) {
  const std::string path = dir_ + "/metrics.csv";
  { MetricsCsv(path, {"coverage"}, kColumns).write(kRow, kColumns); }
  { MetricsCsv(path, {"coverage"}, kColumns).write(kRow, kColumns); }
  const std::string row = "100,2500,7,1.500,-3.25,0.5,0.125\n";
  EXPECT_EQ(read_file(path),
            "episode,env_steps,updates,wall_s,return,coverage,loss/critic\n" + row + row);
}

// Under a file size limit (SIGXFSZ ignored, so write(2) reports EFBIG) the writer stops
// with the file named; what is left is the header and whole rows. In a child: rows past a file size
// limit 50 bytes above the header; exits 3 with the message of the write that failed.
void write_past_a_size_limit(const std::string& path) {
  std::signal(SIGXFSZ, SIG_IGN);
  MetricsCsv csv(path, {"coverage"}, kColumns);
  const auto bytes = static_cast<rlim_t>(fs::file_size(path) + 50);
  const rlimit limit{bytes, bytes};
  setrlimit(RLIMIT_FSIZE, &limit);
  try {
    for (int i = 0; i < 10; ++i) csv.write(kRow, kColumns);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    std::_Exit(3);
  }
  std::_Exit(0);
}

TEST_F(MetricsCsvTest, AWriteErrorStopsWithTheFileNamedAndLeavesNoTornRow) {
  const std::string path = dir_ + "/metrics.csv";
  EXPECT_EXIT(write_past_a_size_limit(path), ::testing::ExitedWithCode(3),
              "metrics.csv: write failed: File too large");
  const std::string text = read_file(path);
  const std::string header = "episode,env_steps,updates,wall_s,return,coverage,loss/critic\n";
  const std::string row = "100,2500,7,1.500,-3.25,0.5,0.125\n";
  EXPECT_EQ(text, header + row) << text;  // the second row did not fit: taken back
}

TEST_F(MetricsCsvTest, RefusesALinkPlantedAtItsName) {
  const std::string victim = dir_ + "/victim.txt";
  write_file_atomic(victim, "keep me\n");
  fs::create_symlink(victim, dir_ + "/metrics.csv");
  EXPECT_THROW(MetricsCsv(dir_ + "/metrics.csv", {"coverage"}, kColumns), std::runtime_error);
  EXPECT_EQ(read_file(victim), "keep me\n");
}

}  // namespace
}  // namespace cimarl
