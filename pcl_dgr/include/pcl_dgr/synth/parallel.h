#pragma once
/// @file OpenMP helpers of the synth room (internal: namespace detail). The room also builds
/// without OpenMP.
#ifdef _OPENMP
#include <omp.h>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN
#endif

namespace pcl_dgr {
namespace synth {
namespace detail {

/// True inside an active parallel region: inner loops then run serially, so that an outer loop
/// over fragments is not oversubscribed by the loops over rays and voxels.
inline bool inParallel()
{
#ifdef _OPENMP
  return omp_in_parallel() != 0;
#else
  return false;
#endif
}

/// Sets the default team size for the lifetime of the guard (0 = leave as is).
class ThreadGuard {
public:
  explicit ThreadGuard(int threads)
  {
#ifdef _OPENMP
    old_ = omp_get_max_threads();
    if (threads > 0) omp_set_num_threads(threads);
#else
    (void)threads;
#endif
  }
  ~ThreadGuard()
  {
#ifdef _OPENMP
    omp_set_num_threads(old_);
#endif
  }
  ThreadGuard(const ThreadGuard&) = delete;
  ThreadGuard& operator=(const ThreadGuard&) = delete;

private:
  int old_ = 1;
};

} // namespace detail
} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
