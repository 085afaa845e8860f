#include "common/files.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <set>
#include <string>

#include <gtest/gtest.h>

namespace cimarl {
namespace {

namespace fs = std::filesystem;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

class Files : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        (fs::temp_directory_path() / ("cimarl_files_test_" + std::to_string(::getpid()))).string();
    fs::remove_all(dir_);
    make_dirs(dir_ + "/run");
    make_dirs(dir_ + "/elsewhere");
    write_file_atomic(victim(), "victim's own bytes");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string victim() const { return dir_ + "/elsewhere/victim.txt"; }
  std::string dir_;
};

TEST_F(Files, AtomicWriteReplacesAndLeavesNoTemp) {
  const std::string path = dir_ + "/run/a.bin";
  write_file_atomic(path, "first");
  write_file_atomic(path, std::string("sec\0nd", 6));
  EXPECT_EQ(read_file(path), std::string("sec\0nd", 6));
  for (const auto& entry : fs::directory_iterator(dir_ + "/run")) {
    EXPECT_EQ(entry.path().filename(), "a.bin") << "left behind: " << entry.path();
  }
}

// `<path>.tmp -> victim` planted beside the target (what the old temporary's name was): the
// write goes to a fresh file, never through the link.
TEST_F(Files, AtomicWriteNeverWritesThroughAPlantedTemporaryLink) {
  const std::string path = dir_ + "/run/report.html";
  fs::create_symlink(victim(), path + ".tmp");
  write_file_atomic(path, "the page");
  EXPECT_EQ(read_file(victim()), "victim's own bytes");
  EXPECT_EQ(read_file(path), "the page");
  EXPECT_FALSE(fs::is_symlink(path));
}

// A link at the target itself is replaced, not followed.
TEST_F(Files, AtomicWriteReplacesALinkAtTheTarget) {
  const std::string path = dir_ + "/run/children.json";
  fs::create_symlink(victim(), path);
  write_file_atomic(path, "{}\n");
  EXPECT_EQ(read_file(victim()), "victim's own bytes");
  EXPECT_FALSE(fs::is_symlink(path));
  EXPECT_EQ(read_file(path), "{}\n");
}

TEST_F(Files, AtomicWriteTakesTheModeLessTheUmask) {
  const std::string path = dir_ + "/run/ckpt.pb";
  const mode_t old = ::umask(077);
  write_file_atomic(path, "secret");
  ::umask(old);
  struct stat st {};
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  write_file_atomic(path, "x", 0640);
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u & ~old);
}

TEST_F(Files, ErrorsNameThePath) {
  EXPECT_NE(error_of([] { read_file("/nonexistent/cimarl/x"); }).find("/nonexistent/cimarl/x"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              write_file_atomic("/nonexistent/cimarl/y", "z");
            }).find("/nonexistent/cimarl/y"),
            std::string::npos);
}

// A folder, a FIFO (never waited on) and a device are refused by what they are.
TEST_F(Files, ReadRefusesWhatIsNotARegularFile) {
  EXPECT_NE(error_of([&] { read_file(dir_ + "/run"); }).find("a directory"), std::string::npos);
  const std::string fifo = dir_ + "/run/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(error_of([&] { read_file(fifo); }).find(fifo + ": a FIFO"), std::string::npos);
  EXPECT_NE(error_of([] { read_file("/dev/zero"); }).find("/dev/zero: a device"),
            std::string::npos);
}

TEST_F(Files, LimitedReadRefusesEmptyAndOversizedFiles) {
  const std::string path = dir_ + "/run/c.pbtxt";
  write_file_atomic(path, "");
  EXPECT_NE(error_of([&] {
              read_file_limited(path, 10, "config file");
            }).find(path + ": empty config file"),
            std::string::npos);
  write_file_atomic(path, std::string(11, 'a'));
  EXPECT_NE(error_of([&] {
              read_file_limited(path, 10, "config file");
            }).find("config file of 11 bytes, larger than the limit of 10"),
            std::string::npos);
  write_file_atomic(path, std::string(10, 'a'));
  EXPECT_EQ(read_file_limited(path, 10, "config file"), std::string(10, 'a'));
}

TEST_F(Files, RequireInsideRefusesLinksThatLeaveTheFolder) {
  const std::string run = dir_ + "/run";
  write_file_atomic(run + "/metrics.csv", "episode\n");
  fs::create_symlink(run + "/metrics.csv", run + "/inner_link.csv");
  fs::create_symlink(victim(), run + "/config.pbtxt");
  fs::create_symlink(dir_ + "/elsewhere", run + "/tb");
  EXPECT_NO_THROW(require_inside(run, run + "/metrics.csv"));
  EXPECT_NO_THROW(require_inside(run, run + "/inner_link.csv"));
  EXPECT_NO_THROW(require_inside(run, run + "/not_there_yet"));
  const std::string msg = error_of([&] { require_inside(run, run + "/config.pbtxt"); });
  EXPECT_NE(msg.find(run + "/config.pbtxt: leads out of " + run), std::string::npos) << msg;
  EXPECT_EQ(msg.find("victim's own bytes"), std::string::npos) << msg;
  EXPECT_NE(error_of([&] { require_inside(run, run + "/tb/victim.txt"); }), "");
  EXPECT_NE(error_of([&] { require_inside(run, run + "/../elsewhere/victim.txt"); }), "");
}

TEST(FilesRandom, RandomWordsDiffer) {
  std::set<uint64_t> seen;
  for (int i = 0; i < 8; ++i) seen.insert(random_u64());
  EXPECT_EQ(seen.size(), 8u);
}

}  // namespace
}  // namespace cimarl
