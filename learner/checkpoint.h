// Checkpoint files: a Checkpoint protobuf inside an envelope of magic, format version,
// payload length and CRC-32C, written atomically (temporary file, fsync, rename).
// A truncated or corrupted file is refused with a message saying which.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "learner/proto/checkpoint.pb.h"

namespace cimarl {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string encode_checkpoint(const proto::Checkpoint& ckpt);
// `origin` names the file in error messages.
proto::Checkpoint decode_checkpoint(const std::string& bytes, const std::string& origin);

void write_checkpoint(const std::string& path, const proto::Checkpoint& ckpt);
proto::Checkpoint read_checkpoint(const std::string& path);

// Run-directory conventions: <run>/checkpoints/ckpt-<episodes, 10 digits>.pb.
std::string checkpoint_dir(const std::string& run_dir);
std::string checkpoint_path(const std::string& run_dir, int64_t episodes);
// The step (episodes) in a checkpoint file's name, -1 if it is not ckpt-<digits>.pb.
int64_t checkpoint_step(const std::string& path);
// Checkpoint files of a run, oldest first by step (the number, not the name's order).
std::vector<std::string> list_checkpoints(const std::string& run_dir);

// The newest checkpoint of a run that reads back intact; a damaged newer one is skipped
// with a warning naming it. Throws CheckpointError when there is none, or when a checkpoint
// is a link that leads out of the run folder.
// `path_out`, if not null, receives the file used.
proto::Checkpoint read_latest_checkpoint(const std::string& run_dir, std::string* path_out);

// A checkpoint file or a run directory (meaning its latest good checkpoint).
proto::Checkpoint read_checkpoint_or_run(const std::string& path, std::string* path_out);

// Removes all but the newest `keep` checkpoints of a run by step. With `newest` (the step
// just written) >= 0, checkpoints past it are removed too: they are not this run's line.
void prune_checkpoints(const std::string& run_dir, int keep, int64_t newest = -1);

}  // namespace cimarl
