// `--set field.path=value` (common/config.cc apply_override): one assignment changes the one
// field it names and nothing else.
#include <google/protobuf/descriptor.h>

#include "common/config.h"
#include "tests/fuzz/file_fixtures.h"
#include "tests/fuzz/fuzz_input.h"

using namespace cimarl;
namespace pb = google::protobuf;

namespace {

// Clears the field at `path` ("train.batch_size") in `m`; false if there is none.
bool clear_path(pb::Message& m, const std::string& path) {
  const auto dot = path.find('.');
  const pb::FieldDescriptor* f = m.GetDescriptor()->FindFieldByName(path.substr(0, dot));
  if (f == nullptr) return false;
  if (dot == std::string::npos) {
    m.GetReflection()->ClearField(&m, f);
    return true;
  }
  if (f->cpp_type() != pb::FieldDescriptor::CPPTYPE_MESSAGE || f->is_repeated()) return false;
  return clear_path(*m.GetReflection()->MutableMessage(&m, f), path.substr(dot + 1));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const config::ExperimentConfig base = fuzz::override_base_config();
  const std::string assignment(reinterpret_cast<const char*>(data), size);
  config::ExperimentConfig cfg = base;
  try {
    apply_override(cfg, assignment);
  } catch (const ConfigError&) {
    return 0;
  }
  const std::string path = assignment.substr(0, assignment.find('='));
  config::ExperimentConfig before = base;
  CIMARL_FUZZ_CHECK(clear_path(cfg, path) && clear_path(before, path));
  // (clear_path marks the sub-messages on the way present in both, so they compare equal.)
  CIMARL_FUZZ_CHECK(cfg.SerializeAsString() == before.SerializeAsString());
  return 0;
}
