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

// One role of the distributed system writing a run folder (`cimarl replay|learner|worker
// --out DIR`): an exclusive flock on <dir>/<role>.lock for the process's life, so that two
// replays, two learners or two workers of one id never write the same files. Launch holds
// the folder's run.lock and its children their role locks; a killed role's lock goes with
// its process. Throws std::runtime_error naming the folder and the holder's process id.
class RoleLock {
 public:
  RoleLock(const std::string& dir, const std::string& role);  // role: "replay", "worker3", ...
  ~RoleLock();
  RoleLock(const RoleLock&) = delete;
  RoleLock& operator=(const RoleLock&) = delete;

 private:
  int fd_ = -1;
};

// The lock file of a run folder.
std::string run_lock_path(const std::string& dir);

}  // namespace cimarl
