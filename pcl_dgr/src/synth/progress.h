#pragma once
// Progress and timing of the synth room's generators (dataset, object scans, sequences), private to
// src/synth.

#include <pcl_dgr/synth/dataset.h>

#include <chrono>
#include <cstddef>

namespace pcl_dgr {
namespace synth {
namespace detail {

inline double secondsSince(std::chrono::steady_clock::time_point t0)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Serialises progress reports coming from worker threads.
inline void report(const ProgressCallback& cb, const char* stage, std::size_t done, std::size_t total)
{
  if (!cb)
    return;
#pragma omp critical(pcl_dgr_synth_progress)
  cb(stage, done, total);
}

} // namespace detail
} // namespace synth
} // namespace pcl_dgr
