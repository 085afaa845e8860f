#include "common/config.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>

#include "common/files.h"

namespace cimarl {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, ParsesTextAndKeepsDefaults) {
  auto cfg = parse_config_text("scenario: \"simple_spread\"\ntrain { batch_size: 256 }\n", "x");
  EXPECT_EQ(cfg.scenario(), "simple_spread");
  EXPECT_EQ(cfg.train().batch_size(), 256);
  EXPECT_FLOAT_EQ(cfg.train().gamma(), 0.95f);
  EXPECT_EQ(cfg.network().hidden(), 64);
}

TEST(Config, ParseErrorNamesOriginLineAndField) {
  const std::string msg =
      error_of([] { parse_config_text("train {\n  batch_sise: 3\n}\n", "configs/bad.pbtxt"); });
  EXPECT_NE(msg.find("configs/bad.pbtxt"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("batch_sise"), std::string::npos) << msg;
}

TEST(Config, BadValueTypeIsRefused) {
  const std::string msg = error_of([] { parse_config_text("seed: \"abc\"\n", "f.pbtxt"); });
  EXPECT_NE(msg.find("f.pbtxt"), std::string::npos) << msg;
}

TEST(Config, OverrideSetsNestedScalarsAndStrings) {
  config::ExperimentConfig cfg;
  apply_overrides(cfg, {"train.batch_size=32", "scenario=sparse_domain", "curiosity.enabled=true",
                        "curiosity.assignment=UNIFORM", "train.gamma=0.5"});
  EXPECT_EQ(cfg.train().batch_size(), 32);
  EXPECT_EQ(cfg.scenario(), "sparse_domain");
  EXPECT_TRUE(cfg.curiosity().enabled());
  EXPECT_EQ(cfg.curiosity().assignment(), config::CuriosityConfig::UNIFORM);
  EXPECT_FLOAT_EQ(cfg.train().gamma(), 0.5f);
}

TEST(Config, OverrideErrorsNameFieldAndValue) {
  config::ExperimentConfig cfg;
  std::string msg = error_of([&] { apply_override(cfg, "train.batch=3"); });
  EXPECT_NE(msg.find("no field 'batch'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("batch_size"), std::string::npos) << msg;  // lists the known fields
  msg = error_of([&] { apply_override(cfg, "train.batch_size=many"); });
  EXPECT_NE(msg.find("train.batch_size"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'many'"), std::string::npos) << msg;
  msg = error_of([&] { apply_override(cfg, "train"); });
  EXPECT_NE(msg.find("field.path=value"), std::string::npos) << msg;
  msg = error_of([&] { apply_override(cfg, "train=3"); });
  EXPECT_NE(msg.find("is a message"), std::string::npos) << msg;
}

// Found by tests/fuzz/set_override: a path through a scalar ("seed.=1") made Protobuf's
// reflection abort the process instead of refusing the flag.
TEST(Config, OverridePathThroughAScalarIsRefused) {
  config::ExperimentConfig cfg;
  std::string msg = error_of([&] { apply_override(cfg, "seed.=1"); });
  EXPECT_NE(msg.find("'seed' is a uint64 field"), std::string::npos) << msg;
  msg = error_of([&] { apply_override(cfg, "train.gamma.x=1"); });
  EXPECT_NE(msg.find("train.gamma.x"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no field 'x'"), std::string::npos) << msg;
  EXPECT_EQ(cfg.SerializeAsString(), config::ExperimentConfig().SerializeAsString());
}

// A value is one value of the named field: text after it must not reach other fields.
TEST(Config, OverrideValueCannotSetOtherFields) {
  config::ExperimentConfig cfg;
  std::string msg = error_of([&] { apply_override(cfg, "seed=1 algorithm: \"maac\""); });
  EXPECT_NE(msg.find("--set seed"), std::string::npos) << msg;
  EXPECT_NE(msg.find("sets other fields"), std::string::npos) << msg;
  msg = error_of([&] { apply_override(cfg, "train.batch_size=8\ngamma: 2"); });
  EXPECT_NE(msg.find("sets other fields"), std::string::npos) << msg;
  EXPECT_EQ(cfg.SerializeAsString(), config::ExperimentConfig().SerializeAsString());
  apply_override(cfg, "dds.run_id=a b: 3");  // a string value is quoted whole
  EXPECT_EQ(cfg.dds().run_id(), "a b: 3");
}

TEST(Config, ValidateNamesFieldAndValue) {
  config::ExperimentConfig cfg;
  cfg.mutable_train()->set_batch_size(0);
  std::string msg = error_of([&] { validate(cfg, "run.pbtxt"); });
  EXPECT_NE(msg.find("run.pbtxt"), std::string::npos) << msg;
  EXPECT_NE(msg.find("train.batch_size = 0"), std::string::npos) << msg;
  cfg = config::ExperimentConfig();
  cfg.set_algorithm("qmix");
  msg = error_of([&] { validate(cfg, "run.pbtxt"); });
  EXPECT_NE(msg.find("'qmix'"), std::string::npos) << msg;
  cfg = config::ExperimentConfig();
  EXPECT_EQ(error_of([&] { validate(cfg, "ok"); }), "");
}

// NaN and infinity are refused in every float field, also in those without a range.
TEST(Config, FloatsMustBeFinite) {
  config::ExperimentConfig cfg;
  apply_overrides(cfg, {"maac.reward_scale=inf"});
  std::string msg = error_of([&] { validate(cfg, "run.pbtxt"); });
  EXPECT_NE(msg.find("run.pbtxt: field maac.reward_scale = inf: must be finite"), std::string::npos)
      << msg;
  cfg = config::ExperimentConfig();
  apply_overrides(cfg, {"env.goal_range=nan"});
  msg = error_of([&] { validate(cfg, "run.pbtxt"); });
  EXPECT_NE(msg.find("env.goal_range = nan"), std::string::npos) << msg;
}

TEST(Config, LimitsAreRangeChecked) {
  config::ExperimentConfig cfg;
  apply_overrides(cfg, {"limits.max_tracked_workers=0"});
  std::string msg = error_of([&] { validate(cfg, "run.pbtxt"); });
  EXPECT_NE(msg.find("limits.max_tracked_workers = 0"), std::string::npos) << msg;
  cfg = config::ExperimentConfig();
  apply_overrides(cfg, {"limits.status_reader_instances=2000000"});
  msg = error_of([&] { validate(cfg, "run.pbtxt"); });
  EXPECT_NE(msg.find("limits.status_reader_instances = 2000000"), std::string::npos) << msg;
  cfg = config::ExperimentConfig();
  apply_overrides(cfg,
                  {"limits.max_pending_requests=8", "limits.max_pending_requests_per_learner=9"});
  msg = error_of([&] { validate(cfg, "run.pbtxt"); });
  EXPECT_NE(msg.find("limits.max_pending_requests_per_learner = 9"), std::string::npos) << msg;
  EXPECT_NE(msg.find("limits.max_pending_requests (8)"), std::string::npos) << msg;
  cfg = config::ExperimentConfig();
  apply_overrides(cfg,
                  {"limits.max_pending_requests=8", "limits.max_pending_requests_per_learner=8"});
  EXPECT_EQ(error_of([&] { validate(cfg, "ok"); }), "");
}

TEST(Config, TextRoundTrip) {
  config::ExperimentConfig cfg;
  apply_overrides(cfg, {"train.batch_size=77", "seed=9"});
  const auto back = parse_config_text(to_text(cfg), "roundtrip");
  EXPECT_EQ(back.train().batch_size(), 77);
  EXPECT_EQ(back.seed(), 9u);
}

// `train /tmp` ran the built-in defaults and `train /dev/zero` read until memory ran out:
// a config path must be a non-empty regular file of at most kMaxConfigBytes.
TEST(Config, ConfigPathThatIsNotAConfigFileIsRefused) {
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("cimarl_config_paths_" + std::to_string(::getpid())))
                              .string();
  std::filesystem::remove_all(dir);
  make_dirs(dir);
  const std::string fifo = dir + "/fifo.pbtxt", empty = dir + "/empty.pbtxt",
                    big = dir + "/big.pbtxt";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  write_file_atomic(empty, "");
  write_file_atomic(big, "# " + std::string(kMaxConfigBytes, 'x') + "\n");
  const std::pair<std::string, std::string> cases[] = {
      {dir, dir + ": a directory, not a regular file (config file)"},
      {fifo, fifo + ": a FIFO, not a regular file"},
      {"/dev/zero", "/dev/zero: a device, not a regular file"},
      {empty, empty + ": empty config file"},
      {big, "larger than the limit of 1048576"},
  };
  for (const auto& [file, message] : cases) {
    const std::string path = file;  // a lambda cannot capture a structured binding (C++17)
    const std::string msg = error_of([&] { load_config_file(path); });
    EXPECT_NE(msg.find(message), std::string::npos) << path << ": " << msg;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cimarl
