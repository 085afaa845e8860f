#include "learner/checkpoint.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "common/checksum.h"
#include "common/files.h"

namespace cimarl {
namespace {

constexpr char kMagic[8] = {'C', 'I', 'M', 'A', 'R', 'L', 'C', 'K'};
constexpr uint32_t kFormat = 1;

struct Envelope {
  char magic[8];
  uint32_t format;
  uint32_t crc;     // CRC-32C of the payload
  uint64_t length;  // payload bytes
};

}  // namespace

std::string encode_checkpoint(const proto::Checkpoint& ckpt) {
  std::string payload;
  if (!ckpt.SerializeToString(&payload)) throw CheckpointError("checkpoint serialisation failed");
  Envelope env{};
  std::memcpy(env.magic, kMagic, sizeof(kMagic));
  env.format = kFormat;
  env.crc = crc32c(payload.data(), payload.size());
  env.length = payload.size();
  std::string out(sizeof(env), '\0');
  std::memcpy(out.data(), &env, sizeof(env));
  return out + payload;
}

proto::Checkpoint decode_checkpoint(const std::string& bytes, const std::string& origin) {
  Envelope env{};
  if (bytes.size() < sizeof(env)) {
    throw CheckpointError(origin + ": checkpoint truncated (" + std::to_string(bytes.size()) +
                          " bytes, shorter than its header)");
  }
  std::memcpy(&env, bytes.data(), sizeof(env));
  if (std::memcmp(env.magic, kMagic, sizeof(kMagic)) != 0) {
    throw CheckpointError(origin + ": not a cimarl checkpoint (bad magic)");
  }
  if (env.format != kFormat) {
    throw CheckpointError(origin + ": checkpoint format " + std::to_string(env.format) +
                          ", this build reads format " + std::to_string(kFormat));
  }
  const uint64_t have = bytes.size() - sizeof(env);
  if (have < env.length) {
    throw CheckpointError(origin + ": checkpoint truncated (" + std::to_string(have) + " of " +
                          std::to_string(env.length) + " payload bytes)");
  }
  if (have > env.length) {
    throw CheckpointError(origin + ": checkpoint has " + std::to_string(have - env.length) +
                          " trailing bytes (corrupted)");
  }
  if (checksum_refused(env.crc, crc32c(bytes.data() + sizeof(env), env.length))) {
    throw CheckpointError(origin + ": checkpoint corrupted (checksum mismatch)");
  }
  proto::Checkpoint ckpt;
  if (!ckpt.ParseFromArray(bytes.data() + sizeof(env), static_cast<int>(env.length))) {
    throw CheckpointError(origin + ": checkpoint payload does not parse");
  }
  return ckpt;
}

void write_checkpoint(const std::string& path, const proto::Checkpoint& ckpt) {
  write_file_atomic(path, encode_checkpoint(ckpt));
}

proto::Checkpoint read_checkpoint(const std::string& path) {
  std::string bytes;
  try {
    bytes = read_file(path);
  } catch (const std::runtime_error& e) {
    throw CheckpointError(e.what());
  }
  return decode_checkpoint(bytes, path);
}

std::string checkpoint_dir(const std::string& run_dir) { return run_dir + "/checkpoints"; }

std::string checkpoint_path(const std::string& run_dir, int64_t episodes) {
  char name[64];
  std::snprintf(name, sizeof(name), "ckpt-%010lld.pb", static_cast<long long>(episodes));
  return checkpoint_dir(run_dir) + "/" + name;
}

int64_t checkpoint_step(const std::string& path) {
  const std::string name = std::filesystem::path(path).filename().string();
  constexpr size_t kPrefix = 5, kSuffix = 3;  // "ckpt-", ".pb"
  if (name.size() <= kPrefix + kSuffix || name.rfind("ckpt-", 0) != 0 ||
      name.compare(name.size() - kSuffix, kSuffix, ".pb") != 0) {
    return -1;
  }
  const std::string digits = name.substr(kPrefix, name.size() - kPrefix - kSuffix);
  if (digits.size() > 18 || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stoll(digits);
}

std::vector<std::string> list_checkpoints(const std::string& run_dir) {
  std::vector<std::pair<int64_t, std::string>> found;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(checkpoint_dir(run_dir), ec)) {
    const int64_t step = checkpoint_step(entry.path().string());
    if (step >= 0) found.emplace_back(step, entry.path().string());
  }
  std::sort(found.begin(), found.end());  // by step, not by name
  std::vector<std::string> out;
  out.reserve(found.size());
  for (auto& [step, path] : found) out.push_back(std::move(path));
  return out;
}

proto::Checkpoint read_latest_checkpoint(const std::string& run_dir, std::string* path_out) {
  const auto files = list_checkpoints(run_dir);
  std::string last_error;
  for (auto it = files.rbegin(); it != files.rend(); ++it) {
    try {
      require_inside(run_dir, *it);  // a link planted in the run to a file elsewhere
    } catch (const std::runtime_error& e) {
      throw CheckpointError(e.what());
    }
    try {
      proto::Checkpoint ckpt = read_checkpoint(*it);
      if (path_out != nullptr) *path_out = *it;
      return ckpt;
    } catch (const CheckpointError& e) {
      spdlog::warn("skipping damaged checkpoint: {}", e.what());
      last_error = e.what();
    }
  }
  if (files.empty()) {
    throw CheckpointError(run_dir + ": no checkpoint in " + checkpoint_dir(run_dir));
  }
  throw CheckpointError(run_dir + ": no intact checkpoint (last error: " + last_error + ")");
}

proto::Checkpoint read_checkpoint_or_run(const std::string& path, std::string* path_out) {
  if (std::filesystem::is_directory(path)) return read_latest_checkpoint(path, path_out);
  if (path_out != nullptr) *path_out = path;
  return read_checkpoint(path);
}

void prune_checkpoints(const std::string& run_dir, int keep, int64_t newest) {
  const auto files = list_checkpoints(run_dir);  // by step
  std::vector<std::string> kept;
  for (const std::string& file : files) {
    std::error_code ec;
    if (newest >= 0 && checkpoint_step(file) > newest) {
      // Past the one just written: left by the run this one resumed before (damaged ones
      // that resume skipped); kept, they would outrank the run's own.
      spdlog::warn("{}: removed, past the checkpoint just written (episode {})", file, newest);
      std::filesystem::remove(file, ec);
    } else {
      kept.push_back(file);
    }
  }
  for (size_t i = 0; i + keep < kept.size(); ++i) {
    std::error_code ec;
    std::filesystem::remove(kept[i], ec);
  }
}

}  // namespace cimarl
