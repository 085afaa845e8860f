// Loading, overriding and validating experiment configurations.
#pragma once

#include <string>
#include <vector>

#include <google/protobuf/io/tokenizer.h>

#include "common/proto/config.pb.h"

namespace cimarl {

// Raised for every configuration problem; the message names the file, field and value.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Keeps the first error of a Protobuf text-format parse as "line L, column C: message" (for
// messages that name the file, line and field); warnings are ignored.
class FirstParseError : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int line, int column, const std::string& message) override {
    if (first_.empty()) {
      first_ = "line " + std::to_string(line + 1) + ", column " + std::to_string(column + 1) +
               ": " + message;
    }
  }
  void AddWarning(int, int, const std::string&) override {}
  const std::string& first() const { return first_; }

 private:
  std::string first_;
};

// Parses a text-format ExperimentConfig. `origin` names the source in error messages.
config::ExperimentConfig parse_config_text(const std::string& text, const std::string& origin);

// The largest config file read (the shipped ones are about 1 KiB).
constexpr size_t kMaxConfigBytes = 1 << 20;

// Reads and parses a configs/*.pbtxt file: a non-empty regular file of at most
// kMaxConfigBytes (a folder, FIFO, device or empty file is refused naming the path).
config::ExperimentConfig load_config_file(const std::string& path);

// Applies one `field.path=value` override (e.g. `train.batch_size=256`).
void apply_override(config::ExperimentConfig& cfg, const std::string& assignment);

// Applies overrides in order.
void apply_overrides(config::ExperimentConfig& cfg, const std::vector<std::string>& assignments);

// Checks ranges and cross-field rules; throws ConfigError naming `origin` and the field.
void validate(const config::ExperimentConfig& cfg, const std::string& origin);

// The configuration as text format, for run directories and checkpoints.
std::string to_text(const config::ExperimentConfig& cfg);

}  // namespace cimarl
