// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <cstddef>

namespace ddpd::app {

// Maps in `bytes` of free heap in one system call, so that the allocations of a small run do not
// fault one page at a time. On the VMs ddpd was measured on, a first-touch page fault costs about
// 12 us (and up to 70 us under load) against about 1 us a page for MADV_POPULATE_WRITE; a paper
// CSTR solve touched about 110 heap pages, and mapping them first saved 0.6-1.0 ms of CPU in what
// was then a 15 ms process (docs/performance.md, process start). Runs that need more heap fault
// as before beyond it. glibc only (M_TOP_PAD keeps the populated pages as free top
// memory); a no-op where the kernel lacks MADV_POPULATE_WRITE (before Linux 5.14).
void PrefaultHeap(std::size_t bytes);

}  // namespace ddpd::app
