// DDS domain ids for tests, one helper for every test that starts DDS (in-process roles,
// `cimarl launch`, the netns script uses the same lock files).
//
// Range: domains 20..199 belong to tests (0..19 are left to users, the configs use 0; the
// benchmarks use 201..212). A test process claims each domain it uses by holding an
// exclusive lock on /tmp/cimarl-test-domains/<id>.lock for as long as it lives (the kernel
// drops the lock when the process ends, however it ends), starting its search at a place
// drawn from its process id, so two test runs on one host, or ctest -j, never share a
// domain. Claiming also clears CYCLONEDDS_URI: a test never leaves loopback because of the
// environment it was started from (the ctest ENVIRONMENT properties clear it too).
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>

namespace cimarl::test_support {

constexpr int kFirstTestDomain = 20;
constexpr int kLastTestDomain = 199;
inline const char* const kTestDomainLockDir = "/tmp/cimarl-test-domains";

// Holds the lock on `domain` for this process if no other process holds it.
inline bool try_claim_domain(int domain) {
  ::mkdir(kTestDomainLockDir, 01777);
  ::chmod(kTestDomainLockDir, 01777);  // every user's tests share the directory (umask)
  const std::string path = std::string(kTestDomainLockDir) + "/" + std::to_string(domain) + ".lock";
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) return false;  // another user's file we cannot open: theirs
  ::fchmod(fd, 0666);
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return false;
  }
  return true;  // fd stays open: the lock lasts as long as this process
}

// The domain this process uses for `key` (the same key, the same domain; different keys,
// different domains), claimed on first use. Throws if every test domain is taken.
inline int test_domain(int key) {
  static std::mutex mutex;
  static std::map<int, int> claimed;  // key -> domain
  static std::set<int> mine;
  const std::lock_guard<std::mutex> lock(mutex);
  ::unsetenv("CYCLONEDDS_URI");
  const auto it = claimed.find(key);
  if (it != claimed.end()) return it->second;
  constexpr int kCount = kLastTestDomain - kFirstTestDomain + 1;
  const int start = static_cast<int>(::getpid() % kCount);
  for (int i = 0; i < kCount; ++i) {
    const int domain = kFirstTestDomain + (start + i) % kCount;
    if (mine.count(domain) == 0 && try_claim_domain(domain)) {
      mine.insert(domain);
      claimed[key] = domain;
      return domain;
    }
  }
  throw std::runtime_error("no free DDS test domain in " + std::to_string(kFirstTestDomain) + ".." +
                           std::to_string(kLastTestDomain) + " (locks in " + kTestDomainLockDir +
                           ")");
}

}  // namespace cimarl::test_support
