// SPDX-License-Identifier: BSD-3-Clause
#include "heap_prefault.hpp"

#include <cstdint>
#include <cstdlib>

#if defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace ddpd::app {

void PrefaultHeap(std::size_t bytes) {
#if defined(__GLIBC__) && defined(MADV_POPULATE_WRITE)
  // The heap grows by `bytes` past the next request, and free() keeps that much at the top
  // (M_TOP_PAD is also what a trim leaves). Like any mallopt of the thresholds this fixes the
  // mmap threshold at its default 128 KB: blocks above it are mapped and unmapped each time,
  // which the solvers' workspaces, sized once, do not notice.
  if (bytes == 0 || bytes > (1u << 30) || mallopt(M_TOP_PAD, static_cast<int>(bytes)) == 0) return;
  // Small blocks (below the mmap threshold) until the heap has grown once.
  constexpr std::size_t kBlock = 32 << 10;
  constexpr int kMaxBlocks = 64;
  void* blocks[kMaxBlocks];
  int count = 0;
  const void* const old_break = sbrk(0);
  while (count < kMaxBlocks && sbrk(0) == old_break) {
    blocks[count] = std::malloc(kBlock);
    if (!blocks[count]) break;
    ++count;
  }
  if (count > 0) {
    const auto page = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
    const auto begin = reinterpret_cast<std::uintptr_t>(blocks[0]) & ~(page - 1);
    const auto end = reinterpret_cast<std::uintptr_t>(sbrk(0));
    // Pages already present cost nothing here; a failure (an old kernel: EINVAL) only means
    // the pages fault later, as without this call.
    if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_POPULATE_WRITE);
  }
  for (int i = count - 1; i >= 0; --i) std::free(blocks[i]);
#else
  (void)bytes;
#endif
}

}  // namespace ddpd::app
