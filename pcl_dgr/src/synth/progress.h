#pragma once
// What the synth room's generators (dataset, object scans, sequences) share: progress, timing, their
// parallel task loop and the check of their pair-sampling settings. Private to src/synth.

#include <pcl_dgr/synth/dataset.h>

#include <pcl_dgr/synth/parallel.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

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

/// Appends what is wrong with the pair-sampling settings every generator shares.
inline void checkPairSampling(std::ostream& e, int num_pairs, double min_overlap, double max_overlap, double bin_width)
{
  if (num_pairs < 0)
    e << "num_pairs must be >= 0; ";
  if (!(min_overlap >= 0 && max_overlap <= 1 && min_overlap < max_overlap))
    e << "need 0 <= min_overlap < max_overlap <= 1; ";
  if (!(bin_width > 0))
    e << "bin_width must be > 0; ";
}

/// Runs task(k) for every k in [0, n), in parallel unless already inside a parallel region, and
/// reports each one finished under `stage` (none when null). Every task runs; then the error of
/// the lowest k that failed, if any, is thrown: the same one whatever the thread count.
template <typename Task>
void runTasks(std::size_t n, Task task, const ProgressCallback& progress = {}, const char* stage = nullptr)
{
  std::vector<std::string> errors(n);
  std::size_t done = 0;
#pragma omp parallel for schedule(dynamic, 1) if (!inParallel())
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(n); ++k) {
    try {
      task(static_cast<std::size_t>(k));
    } catch (const std::exception& e) {
      errors[static_cast<std::size_t>(k)] = e.what();
    }
    if (stage) {
      std::size_t now;
#pragma omp atomic capture
      now = ++done;
      report(progress, stage, now, n);
    }
  }
  for (const std::string& e : errors)
    if (!e.empty())
      throw std::runtime_error(e);
}

} // namespace detail
} // namespace synth
} // namespace pcl_dgr
