// Every numeric flag of every command is range-checked while the command line is parsed
// (cli/flag_checks.h): a bad value is refused at once, before anything starts, with a message
// naming the flag and the value.
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/run_cli.h"

namespace cimarl {
namespace {

using ::testing::HasSubstr;
using testing::run_cimarl;

const std::string kConfig = std::string(CIMARL_SOURCE_DIR) + "/configs/maddpg_simple_spread.pbtxt";

struct Refusal {
  std::string args;
  std::string message;
};

TEST(CliFlags, RefusesOutOfRangeValuesBeforeStarting) {
  const std::string out =
      (std::filesystem::temp_directory_path() / ("cimarl_flags_" + std::to_string(::getpid())))
          .string();
  std::filesystem::remove_all(out);
  const Refusal refusals[] = {
      {"launch " + kConfig + " --out " + out + " --eval-episodes 0",
       "--eval-episodes: 0 is not allowed, must be >= 1"},
      {"launch " + kConfig + " --out " + out + " --workers 0",
       "--workers: 0 is not allowed, must be >= 1"},
      {"launch " + kConfig + " --out " + out + " --workers -2",
       "--workers: -2 is not allowed, must be >= 1"},
      {"launch " + kConfig + " --out " + out + " --episodes 0",
       "--episodes: 0 is not allowed, must be >= 1"},
      {"launch " + kConfig + " --out " + out + " --eval-seed -1",
       "--eval-seed: -1 is not allowed, must be >= 0"},
      {"launch " + kConfig + " --out " + out + " --max-restarts -1",
       "--max-restarts: -1 is not allowed, must be >= 0"},
      {"launch " + kConfig + " --out " + out + " --restart-window 0",
       "--restart-window: 0 is not allowed, must be > 0"},
      {"launch " + kConfig + " --out " + out + " --grace -1",
       "--grace: -1 is not allowed, must be in 0.01..300"},
      {"launch " + kConfig + " --out " + out + " --domain 233",
       "--domain: 233 is not allowed, must be in 0..232"},
      {"train " + kConfig + " --out " + out + " --seed -3",
       "--seed: -3 is not allowed, must be >= 0"},
      {"train " + kConfig + " --out " + out + " --episodes -1",
       "--episodes: -1 is not allowed, must be >= 1"},
      {"eval " + out + " --episodes 0", "--episodes: 0 is not allowed, must be >= 1"},
      {"eval " + out + " --seed -5", "--seed: -5 is not allowed, must be >= 0"},
      {"demo --seed -1", "--seed: -1 is not allowed, must be >= 0"},
      {"demo --envs 0", "--envs: 0 is not allowed, must be >= 1"},
      {"bench env --seconds 0", "--seconds: 0 is not allowed, must be > 0"},
      {"bench update --threads 0", "--threads: 0 is not allowed, must be >= 1"},
      {"worker " + kConfig + " --worker-id -1", "--worker-id: -1 is not allowed, must be in 0.."},
      {"learner " + kConfig + " --out " + out + " --max-participants 0",
       "--max-participants: 0 is not allowed, must be in 1..120"},
      {"dds-config --interface lo --peers 127.0.0.1 --max-participants 121",
       "--max-participants: 121 is not allowed, must be in 1..120"},
      {"dds-config --interface lo --peers 127.0.0.1 --lease-duration 0.1",
       "--lease-duration: 0.1 is not allowed, must be in 0.5..3600"},
      {"dds-config --interface lo --peers 127.0.0.1 --domain 233",
       "--domain: 233 is not allowed, must be in 0..232"},
      {"experiment plan.pbtxt --jobs 0", "--jobs: 0 is not allowed, must be in 1..64"},
      {"render " + out + " --out " + out + " --width 10",
       "--width: 10 is not allowed, must be >= 100"},
      // Hex, other bases and values beyond 64 bits go through the same checks (CLI11 alone
      // would read 0x0 as 0 and 0x10 as 16).
      {"train " + kConfig + " --out " + out + " --episodes 0x0",
       "--episodes: 0x0 is not allowed, must be >= 1 (a decimal integer)"},
      {"launch " + kConfig + " --out " + out + " --workers 0x10",
       "--workers: 0x10 is not allowed, must be >= 1 (a decimal integer)"},
      {"train " + kConfig + " --out " + out + " --seed 99999999999999999999",
       "--seed: 99999999999999999999 is not allowed, must be >= 0 (a decimal integer)"},
      {"eval " + out + " --seed 0b11", "--seed: 0b11 is not allowed, must be >= 0"},
      {"launch " + kConfig + " --out " + out + " --grace 0x1p3",
       "--grace: 0x1p3 is not allowed, must be in 0.01..300 (a decimal number)"},
      {"launch " + kConfig + " --out " + out + " --grace 1e999",
       "--grace: 1e999 is not allowed, must be in 0.01..300 (a decimal number)"},
  };
  for (const Refusal& r : refusals) {
    const auto result = run_cimarl(r.args);
    EXPECT_EQ(result.exit_code, 2) << r.args << "\n" << result.output;
    EXPECT_THAT(result.output, HasSubstr(r.message)) << r.args;
    // Refused while parsing: nothing was started, nothing written.
    EXPECT_FALSE(std::filesystem::exists(out)) << r.args << "\n" << result.output;
  }
}

TEST(CliFlags, LaunchRefusesADelayCapBelowTheDelayBeforeStarting) {
  const std::string out =
      (std::filesystem::temp_directory_path() / ("cimarl_flags_d_" + std::to_string(::getpid())))
          .string();
  std::filesystem::remove_all(out);
  const auto r = run_cimarl("launch " + kConfig + " --out " + out +
                            " --restart-delay 2 --restart-delay-max 1");
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--restart-delay-max (1) must be >= --restart-delay (2)"));
  EXPECT_FALSE(std::filesystem::exists(out)) << r.output;
}

TEST(CliFlags, AcceptsValuesInRangeAndDocumentsSupervision) {
  const auto demo = run_cimarl("demo --envs 2 --episodes 2 --seed 0");
  EXPECT_EQ(demo.exit_code, 0) << demo.output;
  const auto help = run_cimarl("launch --help");
  EXPECT_EQ(help.exit_code, 0) << help.output;
  for (const char* flag :
       {"--max-restarts", "--restart-window", "--restart-delay", "--restart-delay-max"}) {
    EXPECT_THAT(help.output, HasSubstr(flag));
  }
  EXPECT_THAT(help.output, HasSubstr("INT:>= 1"));  // the range is in the help
}

}  // namespace
}  // namespace cimarl
