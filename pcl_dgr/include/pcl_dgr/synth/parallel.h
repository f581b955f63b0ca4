#pragma once
/// @file OpenMP helpers of the synth room (internal: namespace detail). The room also builds
/// without OpenMP; the scoped team size is pcl_dgr::ScopedOmpThreads (omp_threads.h).
#ifdef _OPENMP
#include <omp.h>
#endif

#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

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

} // namespace detail
} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
