// SPDX-License-Identifier: BSD-3-Clause
// ddpd's main() maps in the first half megabyte of heap in one call (apps/ddpd/heap_prefault):
// the pages must then be resident (mincore), and the heap must behave as before.

#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "../../apps/ddpd/heap_prefault.hpp"
#include "skip.hpp"

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DDPD_TEST_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define DDPD_TEST_ASAN 1
#endif

TEST_CASE("PrefaultHeap: the heap it adds is resident, and allocations work as before") {
#if defined(DDPD_TEST_ASAN) || !defined(__GLIBC__)
  DDPD_SKIP("glibc's own malloc only (ASan's allocator does not grow the heap with brk)");
#else
  const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  const std::size_t bytes = 1 << 20;
  ddpd::app::PrefaultHeap(bytes);
  // The free memory at the top of the heap (what the next allocations are cut from) is at least
  // the request; free() trims down to it, not below.
  const std::size_t top = mallinfo2().keepcost;
  CHECK(top >= bytes);
  const auto heap_end = reinterpret_cast<std::uintptr_t>(sbrk(0));
  const std::uintptr_t begin = (heap_end - top + page - 1) / page * page;
  const std::size_t pages = (heap_end - begin) / page;
  std::vector<unsigned char> resident(pages);
  REQUIRE(mincore(reinterpret_cast<void*>(begin), pages * page, resident.data()) == 0);
  std::size_t count = 0;
  for (unsigned char r : resident) count += r & 1;
  // Every page: MADV_POPULATE_WRITE maps the whole range or fails (then this test fails).
  CHECK(count == pages);

  // A block the size of a small solve's workspace comes from that memory and holds its bytes.
  auto* block = static_cast<unsigned char*>(std::malloc(bytes / 2));
  REQUIRE(block != nullptr);
  const auto at = reinterpret_cast<std::uintptr_t>(block);
  CHECK(at >= begin - page);  // cut from that top memory
  CHECK(at + bytes / 2 <= heap_end);
  std::memset(block, 0xa5, bytes / 2);
  CHECK(block[0] == 0xa5);
  CHECK(block[bytes / 2 - 1] == 0xa5);
  std::free(block);
  // A zero request changes nothing.
  const auto before_zero = reinterpret_cast<std::uintptr_t>(sbrk(0));
  ddpd::app::PrefaultHeap(0);
  CHECK(reinterpret_cast<std::uintptr_t>(sbrk(0)) == before_zero);
#endif
}
