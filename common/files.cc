#include "common/files.h"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace cimarl {
namespace {

namespace fs = std::filesystem;

std::string errno_text() { return std::strerror(errno); }

// What a file that is not a regular one is, for messages.
std::string kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

// Creates `<path>.tmp-<16 hex digits>` exclusively, never through a link; fills `tmp`.
int create_temporary(const std::string& path, mode_t mode, std::string* tmp) {
  for (int attempt = 0; attempt < 16; ++attempt) {
    char suffix[24];
    std::snprintf(suffix, sizeof(suffix), ".tmp-%016llx",
                  static_cast<unsigned long long>(random_u64()));
    *tmp = path + suffix;
    const int fd = ::open(tmp->c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, mode);
    if (fd >= 0 || errno != EEXIST) return fd;
  }
  errno = EEXIST;
  return -1;
}

// Opens `path` for reading without blocking on a FIFO and refuses anything but a regular
// file; returns the descriptor and its size.
int open_regular(const std::string& path, const std::string& what, off_t* size) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(path + ": cannot open " + what + ": " + errno_text());
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const std::string why = errno_text();
    ::close(fd);
    throw std::runtime_error(path + ": cannot stat " + what + ": " + why);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw std::runtime_error(path + ": " + kind_of(st.st_mode) + ", not a regular file (" + what +
                             ")");
  }
  *size = st.st_size;
  return fd;
}

std::string read_all(int fd, const std::string& path, size_t max_bytes) {
  std::string out;
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof(buf));
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = errno_text();
      ::close(fd);
      throw std::runtime_error(path + ": read failed: " + why);
    }
    if (n == 0) break;
    out.append(buf, static_cast<size_t>(n));
    if (out.size() > max_bytes) {
      ::close(fd);
      throw std::runtime_error(path + ": larger than " + std::to_string(max_bytes) + " bytes");
    }
  }
  ::close(fd);
  return out;
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& bytes, mode_t mode) {
  write_file_atomic(path, std::vector<std::string_view>{bytes}, mode);
}

void write_file_atomic(const std::string& path, const std::vector<std::string_view>& pieces,
                       mode_t mode) {
  std::string tmp;
  const int fd = create_temporary(path, mode, &tmp);
  if (fd < 0) throw std::runtime_error(tmp + ": cannot create: " + errno_text());
  auto fail = [&](const std::string& what) {
    const std::string why = errno_text();
    ::close(fd);
    ::unlink(tmp.c_str());
    throw std::runtime_error(tmp + ": " + what + " failed: " + why);
  };
  for (const std::string_view bytes : pieces) {
    size_t off = 0;
    while (off < bytes.size()) {
      const ssize_t n = ::write(fd, bytes.data() + off, bytes.size() - off);
      if (n < 0) {
        if (errno == EINTR) continue;
        fail("write");
      }
      off += static_cast<size_t>(n);
    }
  }
  if (::fsync(fd) != 0) fail("fsync");
  if (::close(fd) != 0) {
    const std::string why = errno_text();
    ::unlink(tmp.c_str());
    throw std::runtime_error(tmp + ": close failed: " + why);
  }
  // rename() replaces `path` itself, a link included: it never writes through one.
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = errno_text();
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": rename failed: " + why);
  }
  // Make the rename itself durable.
  const std::string dir = fs::path(path).parent_path().string();
  const int dfd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

std::string read_file(const std::string& path) {
  off_t size = 0;
  const int fd = open_regular(path, "file", &size);
  return read_all(fd, path, SIZE_MAX);
}

std::string read_file_limited(const std::string& path, size_t max_bytes, const std::string& what) {
  off_t size = 0;
  const int fd = open_regular(path, what, &size);
  if (static_cast<uint64_t>(size) > max_bytes) {
    ::close(fd);
    throw std::runtime_error(path + ": " + what + " of " + std::to_string(size) +
                             " bytes, larger than the limit of " + std::to_string(max_bytes));
  }
  std::string text = read_all(fd, path, max_bytes);
  if (text.empty()) throw std::runtime_error(path + ": empty " + what);
  return text;
}

void require_inside(const std::string& folder, const std::string& path) {
  std::error_code ec;
  const fs::path root = fs::canonical(folder, ec);
  if (ec) throw std::runtime_error(folder + ": " + ec.message());
  const fs::path real = fs::weakly_canonical(path, ec);
  if (ec) throw std::runtime_error(path + ": " + ec.message());
  if (std::mismatch(root.begin(), root.end(), real.begin(), real.end()).first != root.end()) {
    throw std::runtime_error(path + ": leads out of " + folder + " (a symbolic link to " +
                             real.string() + "); refused");
  }
}

void make_dirs(const std::string& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) throw std::runtime_error(path + ": cannot create directory: " + ec.message());
}

uint64_t random_u64() {
  uint64_t v = 0;
  auto* p = reinterpret_cast<unsigned char*>(&v);
  size_t got = 0;
  while (got < sizeof(v)) {
    const ssize_t n = ::getrandom(p + got, sizeof(v) - got, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("getrandom failed: ") + errno_text());
    }
    got += static_cast<size_t>(n);
  }
  return v;
}

}  // namespace cimarl
