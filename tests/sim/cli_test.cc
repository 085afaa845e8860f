// The cimarl program's sim, demo and bench env commands, run as a user would.
#include <sys/wait.h>

#include <unistd.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "common/files.h"
#include "tests/support/run_cli.h"

namespace {

const std::string kReference = CIMARL_SHARED_DIR "/testdata/mpe_simple_spread_reference.json";

using cimarl::testing::last_line;
using cimarl::testing::RunResult;

RunResult run(const std::string& args) { return cimarl::testing::run_cimarl(args); }

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("cimarl_sim_cli_test_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

  std::filesystem::path dir_;
};

TEST_F(CliTest, ReplayOfTheReferencePasses) {
  const RunResult r = run("sim replay --reference " + kReference);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(last_line(r.output).rfind("cases 24, max_abs_error ", 0), 0u) << r.output;
  EXPECT_NE(last_line(r.output).find(", tolerance 1e-06, PASS"), std::string::npos) << r.output;
}

TEST_F(CliTest, ReplayFailsBelowItsAccuracy) {
  const RunResult r = run("sim replay --reference " + kReference + " --tolerance 1e-9");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(last_line(r.output).find("FAIL"), std::string::npos) << r.output;
}

TEST_F(CliTest, ReplayRejectsMalformedFiles) {
  nlohmann::json ref = nlohmann::json::parse(cimarl::read_file(kReference));
  nlohmann::json missing = ref;
  missing["cases"][3]["steps"][7].erase("agent_pos");
  nlohmann::json short_row = ref;
  short_row["cases"][1]["landmark_pos"][2] = {0.5};
  nlohmann::json wrong_rows = ref;
  wrong_rows["cases"][0]["steps"][2]["obs"].erase(0);
  const struct {
    std::string name, text, message;
  } bad[] = {
      {"missing.json", missing.dump(), "missing.json: case 3: step 7: missing key 'agent_pos'"},
      {"short_row.json", short_row.dump(),
       "short_row.json: case 1: key 'landmark_pos': row 2: expected 2 numbers, got 1"},
      {"wrong_rows.json", wrong_rows.dump(),
       "wrong_rows.json: case 0: step 2: key 'obs': expected 3 rows, got 2"},
      {"not_json.json", "{\"cases\": [", "not_json.json: not valid JSON"},
      {"no_cases.json", "{}", "no_cases.json: missing key 'cases'"},
  };
  for (const auto& b : bad) {
    const RunResult r = run("sim replay --reference " + write(b.name, b.text));
    EXPECT_EQ(r.exit_code, 2) << b.name << ": " << r.output;
    EXPECT_NE(r.output.find("cimarl sim replay: error: "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(b.message), std::string::npos) << r.output;
  }
  const RunResult absent = run("sim replay --reference " + (dir_ / "absent.json").string());
  EXPECT_EQ(absent.exit_code, 2) << absent.output;
  EXPECT_NE(absent.output.find("absent.json"), std::string::npos) << absent.output;
}

TEST_F(CliTest, UnknownScenarioIsAClearError) {
  for (const std::string& args : {std::string("demo --scenario nope --episodes 1"),
                                  std::string("bench env --scenario nope --seconds 0.01")}) {
    const RunResult r = run(args);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(
        r.output.find(
            "error: unknown scenario 'nope' (known: simple_spread, sparse_spread, sparse_domain, "
            "turtlebot3_nav)"),
        std::string::npos)
        << r.output;
  }
}

TEST_F(CliTest, DemoReportsWhatItDid) {
  const RunResult r = run("demo --scenario sparse_domain --envs 8 --episodes 16 --seed 3");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("scenario sparse_domain"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("episodes 16 (16 ended), env steps 720"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("mean over 16 episodes: return"), std::string::npos) << r.output;
  // 8 envs stepping together end 8 episodes at once: asking for 12 ends 16, averages 12.
  const RunResult partial = run("demo --scenario sparse_domain --envs 8 --episodes 12 --seed 3");
  EXPECT_NE(partial.output.find("episodes 12 (16 ended)"), std::string::npos) << partial.output;
}

TEST_F(CliTest, BenchEnvJsonLastLine) {
  const RunResult r =
      run("bench env --scenario simple_spread --envs 16 --threads 2 --seconds 0.05 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json result = nlohmann::json::parse(last_line(r.output));
  EXPECT_GT(result.at("steps_per_s").get<double>(), 0.0);
  EXPECT_EQ(result.at("scenario"), "simple_spread");
  EXPECT_EQ(result.at("envs"), 16);
  EXPECT_EQ(result.at("threads"), 2);
  EXPECT_TRUE(result.contains("cpu"));
  EXPECT_EQ(run("bench").exit_code == 0, false);  // a sub-subcommand is required
}

TEST_F(CliTest, BenchEnvTurtlebot3TakesConfigOverrides) {
  for (const std::string fidelity : {"planar", "dynamic"}) {
    const RunResult r =
        run("bench env --scenario turtlebot3_nav --envs 1 --threads 1 --seconds 0.05 --set "
            "env.fidelity=" +
            fidelity + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const nlohmann::json result = nlohmann::json::parse(last_line(r.output));
    EXPECT_GT(result.at("steps_per_s").get<double>(), 0.0);
    EXPECT_EQ(result.at("scenario"), "turtlebot3_nav");
    EXPECT_EQ(result.at("sets").at(0), "env.fidelity=" + fidelity);
  }
  const RunResult bad =
      run("bench env --scenario turtlebot3_nav --seconds 0.05 --set env.fidelity=kinematic");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("env.fidelity = 'kinematic'"), std::string::npos) << bad.output;
}

}  // namespace
