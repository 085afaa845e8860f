#include "common/dds/loopback_sockets.h"

#include <dirent.h>
#include <net/if.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "common/dds/error.h"

namespace cimarl::dds {

std::set<std::pair<int, uint64_t>> udp_sockets() {
  std::set<std::pair<int, uint64_t>> out;
  DIR* dir = opendir("/proc/self/fd");
  if (dir == nullptr) throw DdsError(std::string("cannot list /proc/self/fd: ") + strerror(errno));
  while (const dirent* entry = readdir(dir)) {
    char* end = nullptr;
    const long fd = std::strtol(entry->d_name, &end, 10);
    if (end == entry->d_name || *end != '\0' || fd == dirfd(dir)) continue;
    struct stat st {};
    if (fstat(static_cast<int>(fd), &st) != 0 || !S_ISSOCK(st.st_mode)) continue;
    int domain = 0, type = 0;
    socklen_t len = sizeof(int);
    if (getsockopt(static_cast<int>(fd), SOL_SOCKET, SO_DOMAIN, &domain, &len) != 0) continue;
    len = sizeof(int);
    if (getsockopt(static_cast<int>(fd), SOL_SOCKET, SO_TYPE, &type, &len) != 0) continue;
    if ((domain == AF_INET || domain == AF_INET6) && type == SOCK_DGRAM) {
      out.emplace(static_cast<int>(fd), static_cast<uint64_t>(st.st_ino));
    }
  }
  closedir(dir);
  return out;
}

int bind_to_device(const std::set<std::pair<int, uint64_t>>& sockets, const std::string& device) {
  int bound = 0;
  for (const auto& [fd, inode] : sockets) {
    if (setsockopt(fd, SOL_SOCKET, SO_BINDTODEVICE, device.c_str(),
                   static_cast<socklen_t>(device.size() + 1)) != 0) {
      throw DdsError("binding DDS socket " + std::to_string(fd) + " (inode " +
                     std::to_string(inode) + ") to device " + device + " (SO_BINDTODEVICE): " +
                     strerror(errno) + " (Linux before 5.7 needs CAP_NET_RAW for it)");
    }
    ++bound;
  }
  return bound;
}

std::string bound_device(int fd) {
  char name[IFNAMSIZ + 1] = {};
  socklen_t len = sizeof(name);
  if (getsockopt(fd, SOL_SOCKET, SO_BINDTODEVICE, name, &len) != 0) return "?";
  return std::string(name, strnlen(name, sizeof(name)));
}

}  // namespace cimarl::dds
