// Counts heap allocations in a test binary: malloc is interposed for the whole process, and
// counts calls while allocations_during(fn) runs fn. Include in exactly one source file of
// a test binary (it defines malloc).
#pragma once

#include <malloc.h>

#include <atomic>
#include <cstddef>
#include <functional>

extern "C" void* __libc_malloc(size_t size);  // glibc's allocator behind the interposer

namespace cimarl::test_support {
inline std::atomic<bool> counting_allocations{false};
inline std::atomic<long> allocations{0};
}  // namespace cimarl::test_support

// Replaces malloc for the whole process (glibc allows replacing it alone when the
// replacement hands out glibc's own blocks, so free/realloc stay consistent).
extern "C" void* malloc(size_t size) {
  if (cimarl::test_support::counting_allocations.load(std::memory_order_relaxed)) {
    cimarl::test_support::allocations.fetch_add(1);
  }
  return __libc_malloc(size);
}

namespace cimarl::test_support {

// Heap allocations made while fn runs (on any thread).
inline long allocations_during(const std::function<void()>& fn) {
  allocations = 0;
  counting_allocations = true;
  fn();
  counting_allocations = false;
  return allocations.load();
}

}  // namespace cimarl::test_support
