#pragma once
// The Open3D peer of multi-way registration: Open3D 0.16's reconstruction-system recipe
// (register_fragments + optimize_posegraph) on the same fragments.
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_dgr_bench {

struct Open3dMultiwayResult {
  std::vector<Eigen::Matrix4d> poses; ///< p_0 = T_k p_k
  std::vector<char> placed;
  int edges = 0, pruned = 0;
  double seconds = 0.0; ///< reading included
};

/// Whether the benchmark was built with Open3D.
bool open3dMultiwayAvailable();

/// Open3D's own front end (voxel grid, normals 2 voxels/30 neighbours, FPFH 5 voxels/100), RANSAC
/// for every pair (mutual filter, 1.5 voxels, edge 0.9 + distance checkers, `iterations`, 0.999),
/// edges kept when their information matrix gathers >= 30 % of the smaller fragment
/// (register_fragments.py), neighbours in input order as certain edges and the rest as loop
/// closures, then GlobalOptimizationLevenbergMarquardt with max_correspondence_distance 1.4 voxels,
/// edge_prune_threshold 0.25, preference_loop_closure 5 (the recipe's defaults).
Open3dMultiwayResult runOpen3dMultiway(const std::vector<std::string>& files, double voxel, std::uint64_t seed,
                                       int iterations);

} // namespace pcl_dgr_bench
