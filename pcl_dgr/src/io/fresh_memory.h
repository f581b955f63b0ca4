#pragma once
// Large buffers the readers fill once. Where first-touch page faults are expensive (virtual
// machines: reading a 3.2 MB PLY into a fresh process spent most of its 50 ms in page faults on the
// 2-core machine the benchmarks ran on), asking for transparent huge pages before the first touch turns 512 faults into
// one. Linux only; elsewhere, or when THP is disabled, this is a plain resize.

#include <cstddef>
#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace pcl_dgr {
namespace io {
namespace detail {

inline void adviseHugePages(void* data, std::size_t bytes)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin)
    (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE); // advice only: errors are harmless
#else
  (void)data;
  (void)bytes;
#endif
}

/// v.resize(n), with huge pages advised for the new storage when it is large. The storage is
/// reserved 2 MiB longer (virtual only, never touched) so that everything after its first 2 MiB
/// boundary lies in whole huge pages.
template <typename Vector>
void resizeFresh(Vector& v, std::size_t n)
{
  using T = typename Vector::value_type;
  constexpr std::size_t kHuge = std::size_t(2) << 20;
  const std::size_t bytes = n * sizeof(T);
  if (v.capacity() < n && bytes >= kHuge) {
    v.reserve(n + kHuge / sizeof(T) + 1);
    adviseHugePages(v.data(), v.capacity() * sizeof(T));
  }
  v.resize(n);
}

} // namespace detail
} // namespace io
} // namespace pcl_dgr
