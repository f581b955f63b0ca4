#pragma once
// The benchmark's "from files" mode: what a user pays per pair, reading the two files included.
// Each method runs its own whole pipeline from the files (its reader, its voxels and features, its
// registration); pcl_dgr_register also pays its process start-up.
#include "benchmark/benchmark_data.h"
#include "benchmark/benchmark_report.h"

#include <functional>
#include <string>
#include <vector>

namespace pcl_dgr_bench {

/// Methods of the from-files mode, in report order ("dgr_cli" needs the pcl_dgr_register binary;
/// "o3d_*" need Open3D).
std::vector<std::string> fromFilesMethodNames();

/// What each from-files method runs, for the report's settings list.
std::string fromFilesMethodSettings(const std::string& method);

struct FromFilesOptions {
  std::string register_tool; ///< path of pcl_dgr_register
  std::string scratch_dir;   ///< where moved sources are written (not timed)
  int threads = 1;
  double voxel_size = 0.05;
  /// "outdoor": pcl_dgr_register gets --preset outdoor and the library DGRParameters::outdoor()
  /// (at voxel_size); otherwise the indoor settings (automatic() when voxel_size is 0).
  std::string preset = "indoor";
  std::uint64_t seed = 0;
  SuccessCriteria criteria;
};

/// Runs every method on every problem, one after the other (wall times must not overlap).
/// @param progress called after each (problem, method)
std::vector<ResultRow> runFromFiles(const std::vector<Problem>& problems, const std::vector<std::string>& methods,
                                    const FromFilesOptions& options,
                                    const std::function<void(const std::string&)>& progress);

} // namespace pcl_dgr_bench
