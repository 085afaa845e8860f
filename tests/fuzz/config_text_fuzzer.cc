// Config files (common/config.cc): Protobuf text format, then validate(). What validate()
// accepts must print and parse back to the same config and hold only finite numbers.
#include <cmath>

#include <google/protobuf/descriptor.h>

#include "common/config.h"
#include "tests/fuzz/fuzz_input.h"

using namespace cimarl;
namespace pb = google::protobuf;

namespace {

// Every float and double field set in `m` (recursively) is finite.
bool all_floats_finite(const pb::Message& m) {
  const pb::Reflection* r = m.GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  r->ListFields(m, &fields);
  for (const pb::FieldDescriptor* f : fields) {
    if (f->is_repeated()) continue;  // the config has no repeated numbers
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_FLOAT && !std::isfinite(r->GetFloat(m, f)))
      return false;
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_DOUBLE && !std::isfinite(r->GetDouble(m, f)))
      return false;
    if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE &&
        !all_floats_finite(r->GetMessage(m, f))) {
      return false;
    }
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  config::ExperimentConfig cfg;
  try {
    cfg = parse_config_text(text, "fuzz.pbtxt");
    validate(cfg, "fuzz.pbtxt");
  } catch (const ConfigError&) {
    return 0;
  }
  CIMARL_FUZZ_CHECK(all_floats_finite(cfg));
  // Run directories and checkpoints keep to_text(cfg): it must read back as the same config.
  const config::ExperimentConfig back = parse_config_text(to_text(cfg), "to_text");
  CIMARL_FUZZ_CHECK(back.SerializeAsString() == cfg.SerializeAsString());
  return 0;
}
