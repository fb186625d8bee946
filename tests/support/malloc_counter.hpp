// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Counts heap allocations in a test executable, and the bytes they ask for. Include this header
// in exactly one translation unit of an executable; read g_allocations and g_allocated_bytes.
//
// Normal builds: the C allocation functions (operator new, Eigen's aligned_malloc and
// std::vector all end in malloc / posix_memalign on glibc) are replaced by versions that count
// calls and forward to glibc's __libc_* entry points.
// AddressSanitizer builds: ASan owns malloc (replacing it again breaks its allocator), so the
// count comes from ASan's own allocation hook instead, which it runs for every allocation of
// its allocator (malloc, calloc, realloc, memalign, posix_memalign, operator new): the same
// events, so the tests' exact counts hold in both builds.

#include <errno.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DDPD_MALLOC_COUNTER_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define DDPD_MALLOC_COUNTER_ASAN 1
#endif

namespace {
std::atomic<long> g_allocations{0};
std::atomic<long long> g_allocated_bytes{0};  // requested sizes, frees not subtracted
void* volatile g_sink = nullptr;              // pointers stored here escape: their allocations stay
void Count(size_t bytes) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  g_allocated_bytes.fetch_add(static_cast<long long>(bytes), std::memory_order_relaxed);
}
}  // namespace

#ifdef DDPD_MALLOC_COUNTER_ASAN

#include <sanitizer/allocator_interface.h>

namespace {
void CountHook(const volatile void*, size_t size) { Count(size); }
void IgnoreFree(const volatile void*) {}
// Installed before main, like the replaced functions of the normal build.
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(CountHook, IgnoreFree);
}  // namespace

#else

extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t count, size_t size);
void* __libc_realloc(void* ptr, size_t size);
void* __libc_memalign(size_t alignment, size_t size);
}

extern "C" {
void* malloc(size_t size) noexcept {
  Count(size);
  return __libc_malloc(size);
}
void* calloc(size_t count, size_t size) noexcept {
  Count(count * size);
  return __libc_calloc(count, size);
}
void* realloc(void* ptr, size_t size) noexcept {
  Count(size);
  return __libc_realloc(ptr, size);
}
void* memalign(size_t alignment, size_t size) noexcept {
  Count(size);
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(size_t alignment, size_t size) noexcept {
  Count(size);
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, size_t alignment, size_t size) noexcept {
  Count(size);
  void* p = __libc_memalign(alignment, size);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(size_t size) noexcept {
  Count(size);
  return __libc_memalign(4096, size);
}
}

#endif
