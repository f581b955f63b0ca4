#pragma once
/// @file The scoped OpenMP team size every room shares (the library's one omp_set_num_threads).
/// Header-only, so the rooms that build without PCL and the PCL-facing templates can use it alike.

#ifdef _OPENMP
#include <omp.h>
#endif

#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {

/// @brief Sets the default OpenMP team size for the lifetime of the object (`threads` <= 0:
/// leave it as it is) and restores the previous one afterwards.
class ScopedOmpThreads {
public:
  explicit ScopedOmpThreads(int threads)
  {
#ifdef _OPENMP
    saved_ = omp_get_max_threads();
    if (threads > 0)
      omp_set_num_threads(threads);
#else
    (void)threads;
#endif
  }
  ~ScopedOmpThreads()
  {
#ifdef _OPENMP
    omp_set_num_threads(saved_);
#endif
  }
  ScopedOmpThreads(const ScopedOmpThreads&) = delete;
  ScopedOmpThreads& operator=(const ScopedOmpThreads&) = delete;

private:
  int saved_ = 1;
};

} // namespace pcl_dgr

PCL_DGR_API_END
