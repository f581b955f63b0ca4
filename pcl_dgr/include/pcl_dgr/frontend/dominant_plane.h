#pragma once
/// @file The dominant plane of a cloud (the ground of a LiDAR scan), kept out of feature matching.
///
/// On a spinning LiDAR's scan the ground is most of the voxels, and what FPFH sees there is not the
/// ground (flat everywhere) but the sensor's pattern on it: full voxels near the sensor, rings of
/// voxels farther out, spaced by the range. Two scans taken 10-30 m apart match ground voxels at the
/// same range from their sensors, and those matches agree on the pose that puts one sensor onto the
/// other: on synthetic streets that pose gathered more putative inliers than the true one
/// (benchmarks/results/outdoor). The ground's voxels stay in every other stage (the solver's
/// inlier counts, ICP, the confidence); only their matches are dropped.

#include <Eigen/Core>

#include <cstddef>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief The plane with the most points within `distance`, found by RANSAC.
struct PlaneFit {
  Eigen::Vector4f coefficients = Eigen::Vector4f::Zero(); ///< n.x, n.y, n.z, d with n.p + d = 0, |n| = 1
  std::vector<char> on_plane;                             ///< per point: within `distance` of the plane
  std::size_t inliers = 0;
};

/// @brief pcl::RandomSampleConsensus with pcl::SampleConsensusModelPlane (its fixed seed: the same
/// points give the same plane). Points with non-finite coordinates are never on the plane.
PlaneFit fitDominantPlane(const std::vector<Eigen::Vector3f>& points, double distance);

/// @brief Clears `valid` for the points of the dominant plane, unless fewer than
/// `min_kept_fraction` of the valid points (or fewer than 3) would remain, which leaves `valid`
/// as it was: a cloud that is mostly one plane has nothing else to match. Returns the points cleared.
std::size_t excludeDominantPlane(const std::vector<Eigen::Vector3f>& points, double distance, std::vector<char>& valid,
                                 double min_kept_fraction = 0.1);

} // namespace frontend
} // namespace pcl_dgr

PCL_DGR_API_END
