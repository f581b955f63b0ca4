#pragma once
// A command-line run is short: a pipeline that allocates and frees tens of megabytes pays more for
// fresh pages than for its arithmetic. On the 2-core test machine a 120k-point LiDAR pair took
// 10 900 page faults from files, about a quarter of its wall time; with freed memory kept in the
// process and the heap backed by transparent huge pages it takes under 1 000
// (benchmarks/README.md, "Start-up and memory"). A library must not change its host's allocator, so
// only the tools call this, first thing in main().

#include <cstdint>
#include <cstdlib> // defines __GLIBC__ where it applies

#if defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace pcl_dgr_cli {

/// @brief Keeps freed memory for reuse (no trimming, large blocks from the heap rather than fresh
/// mappings), grows the heap in steps of @p step bytes and asks for huge pages on it. A no-op
/// outside glibc; every call is advice the kernel may ignore.
inline void prepareHeapForShortRun(std::size_t step = std::size_t(64) << 20)
{
#if defined(__GLIBC__)
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(std::size_t(1) << 30));
  mallopt(M_MMAP_THRESHOLD, 32 << 20); // the largest glibc accepts on 64-bit
  mallopt(M_TOP_PAD, static_cast<int>(step));
  mallopt(M_ARENA_MAX, 1); // worker threads' arenas would be fresh mappings without the advice below
  const auto start = reinterpret_cast<std::uintptr_t>(sbrk(0));
  if (void* grow = std::malloc(std::size_t(16) << 20)) // moves the break by 16 MB + step, then stays
    std::free(grow);
  const auto end = reinterpret_cast<std::uintptr_t>(sbrk(0));
  constexpr std::uintptr_t kHugePage = std::uintptr_t(2) << 20;
  const std::uintptr_t first = (start + kHugePage - 1) & ~(kHugePage - 1), last = end & ~(kHugePage - 1);
  if (last > first)
    madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)step;
#endif
}

} // namespace pcl_dgr_cli
