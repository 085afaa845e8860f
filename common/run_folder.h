// A run folder is one run's: a command that writes a run claims its folder (an exclusive
// flock on <dir>/run.lock, held for the run's life, so two writers cannot share it) and a new
// run refuses a folder that already holds files, unless asked to move the old run aside.
#pragma once

#include <string>

namespace cimarl {

enum class RunFolderUse {
  kNew,        // a new run: the folder must be missing or empty
  kContinue,   // continue the run in it (train --resume, launch over its own folder)
  kOverwrite,  // a new run: a non-empty folder is first renamed to <dir>.old-<time>
};

class RunFolderClaim {
 public:
  // Claims `dir` (created if missing) for `use`. Throws std::runtime_error naming the folder:
  // when another process holds its lock (with that process's id), when it is not a folder,
  // and, for kNew, when it holds files (naming some, and --resume / --overwrite).
  RunFolderClaim(const std::string& dir, RunFolderUse use);
  ~RunFolderClaim();
  RunFolderClaim(const RunFolderClaim&) = delete;
  RunFolderClaim& operator=(const RunFolderClaim&) = delete;

  // Where kOverwrite moved the old run ("" if nothing was moved).
  const std::string& moved_to() const { return moved_to_; }

 private:
  int fd_ = -1;
  std::string moved_to_;
};

// The lock file of a run folder.
std::string run_lock_path(const std::string& dir);

}  // namespace cimarl
