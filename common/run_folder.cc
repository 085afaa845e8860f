#include "common/run_folder.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "common/files.h"

namespace cimarl {
namespace {

namespace fs = std::filesystem;

constexpr const char* kLockName = "run.lock";

// "replay.lock", "learner.lock", "worker<k>.lock": RoleLock's files.
bool is_role_lock(const std::string& name) {
  const std::string ext = ".lock";
  return name.size() > ext.size() && name.compare(name.size() - ext.size(), ext.size(), ext) == 0 &&
         (name.rfind("replay", 0) == 0 || name.rfind("learner", 0) == 0 ||
          name.rfind("worker", 0) == 0);
}

// Takes the lock file `path` of `dir` without waiting; returns its descriptor. The holder
// writes its process id into the file, so a refusal can name it (as "in use by `whom`").
int lock_file(const std::string& path, const std::string& dir, const std::string& whom) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw std::runtime_error(path + ": cannot open the lock: " + std::strerror(errno));
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char holder[32] = {0};
    const ssize_t n = ::pread(fd, holder, sizeof(holder) - 1, 0);
    ::close(fd);
    if (err == EWOULDBLOCK) {
      std::string pid = n > 0 ? std::string(holder, static_cast<size_t>(n)) : "";
      pid = pid.substr(0, pid.find_first_not_of("0123456789"));  // the format's own digits
      throw std::runtime_error(dir + ": in use by " + whom + " (process " +
                               (pid.empty() ? "?" : pid) + " holds " + path + ")");
    }
    throw std::runtime_error(path + ": cannot lock: " + std::strerror(err));
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) < 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error(path + ": cannot write the lock: " + why);
  }
  return fd;
}

int lock_folder(const std::string& dir) {
  return lock_file(run_lock_path(dir), dir, "another run");
}

// Up to three names of what `dir` holds besides the lock (in name order), and whether it
// holds anything.
bool holds_files(const std::string& dir, std::string* some) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name != kLockName && !is_role_lock(name)) names.push_back(name);
  }
  std::sort(names.begin(), names.end());
  for (size_t i = 0; i < names.size() && i < 3; ++i) *some += (i ? ", " : "") + names[i];
  if (names.size() > 3) *some += ", ...";
  return !names.empty();
}

// `dir` without trailing slashes; throws when something that is not a folder stands there.
std::string folder_path(const std::string& dir_in) {
  std::string dir = dir_in;
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  if (fs::exists(fs::symlink_status(dir)) && !fs::is_directory(fs::status(dir))) {
    throw std::runtime_error(dir + ": exists and is not a directory");
  }
  return dir;
}

std::string aside_name(const std::string& dir) {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", std::localtime(&now));
  std::string name = dir + ".old-" + stamp;
  for (int k = 2; fs::exists(fs::symlink_status(name)); ++k) {
    name = dir + ".old-" + stamp + "-" + std::to_string(k);
  }
  return name;
}

}  // namespace

std::string run_lock_path(const std::string& dir) { return dir + "/" + kLockName; }

RunFolderClaim::RunFolderClaim(const std::string& dir_in, RunFolderUse use) {
  const std::string dir = folder_path(dir_in);
  if (fs::exists(fs::symlink_status(dir))) {
    const int old_fd = lock_folder(dir);  // a live run's folder is never used or moved
    std::string some;
    if (use == RunFolderUse::kContinue || !holds_files(dir, &some)) {
      fd_ = old_fd;
      return;
    }
    if (use == RunFolderUse::kNew) {
      ::close(old_fd);
      throw std::runtime_error(dir + ": holds another run (" + some + "); pass --resume " + dir +
                               " to continue it, --overwrite to "
                               "move it aside to " +
                               dir + ".old-<time>, or another --out");
    }
    moved_to_ = aside_name(dir);
    if (::rename(dir.c_str(), moved_to_.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      ::close(old_fd);
      throw std::runtime_error(dir + ": cannot move the old run aside to " + moved_to_ + ": " +
                               why);
    }
    ::close(old_fd);  // its lock goes with the old folder
  }
  make_dirs(dir);
  fd_ = lock_folder(dir);
}

RunFolderClaim::~RunFolderClaim() {
  if (fd_ >= 0) ::close(fd_);
}

RoleLock::RoleLock(const std::string& dir_in, const std::string& role) {
  const std::string dir = folder_path(dir_in);
  make_dirs(dir);
  fd_ = lock_file(dir + "/" + role + ".lock", dir, "another " + role);
}

RoleLock::~RoleLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace cimarl
