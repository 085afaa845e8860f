#include "common/build_info.h"

#include <ctime>
#include <fstream>
#include <stdexcept>

#include "build_info_values.h"  // generated: CIMARL_BUILD_COMMIT, CIMARL_BUILD_DESCRIBE

namespace cimarl {
namespace {

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) out += c;
  }
  return out + "\"";
}

}  // namespace

const char* build_commit() { return CIMARL_BUILD_COMMIT; }
const char* build_describe() { return CIMARL_BUILD_DESCRIBE; }

void record_build(const std::string& run_dir, const std::string& command) {
  const std::string path = run_dir + "/trained_by.jsonl";
  char utc[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(utc, sizeof utc, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  std::ofstream out(path, std::ios::app);
  out << "{\"commit\": " << json_string(build_commit())
      << ", \"describe\": " << json_string(build_describe())
      << ", \"command\": " << json_string(command) << ", \"utc\": " << json_string(utc) << "}\n";
  if (!out) throw std::runtime_error(path + ": cannot append");
}

}  // namespace cimarl
