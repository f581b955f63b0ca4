#pragma once
/// @file Point-to-point ICP with the reference's (Open3D's) convergence rules, for DGR's final step.

#include <pcl_dgr/core/rigid_transform.h>

#include <Eigen/Core>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief Options; defaults are Open3D's ICPConvergenceCriteria, which the reference uses.
struct IcpOptions {
  double max_correspondence_distance = 0.10; ///< the reference: 2 x voxel size
  int max_iterations = 30;
  double fitness_change = 1e-6; ///< stop when |delta fitness| and |delta RMSE| both fall below these
  double rmse_change = 1e-6;
  /// Also stop when an iteration moves no source point by more than this (metres; 0: off, the
  /// reference). The bound is exact: the largest motion over the source's bounding box.
  double min_point_motion = 0.0;
};

/// @brief Outcome of ICP.
struct IcpResult {
  bool ok = false; ///< false if no correspondence was ever found (transform = initial)
  RigidTransform transform;
  int iterations = 0;
  double fitness = 0.0; ///< fraction of source points with a target within the distance
  double inlier_rmse = 0.0;
};

/// @brief Nearest neighbour within the distance for every source point (exact, on a hash grid),
/// then a least-squares rigid fit, repeated. Deterministic; parallel over points.
IcpResult pointToPointIcp(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const RigidTransform& initial,
                          const IcpOptions& options = {});

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
