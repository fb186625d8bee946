#pragma once
// Counts heap allocations in a test executable: the C allocation functions (operator new,
// Eigen's aligned_malloc and std::vector all end in malloc / posix_memalign on glibc) are
// replaced by versions that count calls and forward to glibc's __libc_* entry points.
// Include this header in exactly one translation unit of an executable; read g_allocations.

#include <errno.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>

extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t count, size_t size);
void* __libc_realloc(void* ptr, size_t size);
void* __libc_memalign(size_t alignment, size_t size);
}

namespace {
std::atomic<long> g_allocations{0};
void* volatile g_sink = nullptr;  // pointers stored here escape: their allocations stay
void Count() { g_allocations.fetch_add(1, std::memory_order_relaxed); }
}  // namespace

extern "C" {
void* malloc(size_t size) noexcept {
  Count();
  return __libc_malloc(size);
}
void* calloc(size_t count, size_t size) noexcept {
  Count();
  return __libc_calloc(count, size);
}
void* realloc(void* ptr, size_t size) noexcept {
  Count();
  return __libc_realloc(ptr, size);
}
void* memalign(size_t alignment, size_t size) noexcept {
  Count();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(size_t alignment, size_t size) noexcept {
  Count();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, size_t alignment, size_t size) noexcept {
  Count();
  void* p = __libc_memalign(alignment, size);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(size_t size) noexcept {
  Count();
  return __libc_memalign(4096, size);
}
}

