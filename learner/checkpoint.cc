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

std::vector<std::string> list_checkpoints(const std::string& run_dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(checkpoint_dir(run_dir), ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("ckpt-", 0) == 0 && name.size() > 3 && name.substr(name.size() - 3) == ".pb") {
      out.push_back(entry.path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

proto::Checkpoint read_latest_checkpoint(const std::string& run_dir, std::string* path_out) {
  const auto files = list_checkpoints(run_dir);
  std::string last_error;
  for (auto it = files.rbegin(); it != files.rend(); ++it) {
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

void prune_checkpoints(const std::string& run_dir, int keep) {
  auto files = list_checkpoints(run_dir);
  for (size_t i = 0; i + keep < files.size(); ++i) {
    std::error_code ec;
    std::filesystem::remove(files[i], ec);
  }
}

}  // namespace cimarl
