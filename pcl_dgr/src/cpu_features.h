#pragma once
// Run-time choice of SIMD kernels, for every room: the library is built for baseline x86-64 (as
// Debian's PCL), and its AVX2 / AVX-512 paths run only where the CPU has them.

namespace pcl_dgr {
namespace detail {

inline bool cpuHasAvx2Fma()
{
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  static const bool ok = (__builtin_cpu_init(), __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"));
  return ok;
#else
  return false;
#endif
}

inline bool cpuHasAvx512()
{
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  static const bool ok = (__builtin_cpu_init(), __builtin_cpu_supports("avx512f") != 0);
  return ok;
#else
  return false;
#endif
}

} // namespace detail
} // namespace pcl_dgr
