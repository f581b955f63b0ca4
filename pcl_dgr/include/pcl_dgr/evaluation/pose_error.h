#pragma once
/// @file How far an estimated pose is from the truth, and when it counts as a success: the one
/// definition the benchmarks, the tools and training's validation share.

#include <Eigen/Core>

#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace evaluation {

/// @brief RE and TE of the benchmarks.
struct PoseError {
  double rotation_deg = 0.0; ///< the angle of R_estimate^T R_truth, in degrees
  double translation = 0.0;  ///< ||t_estimate - t_truth||, in the clouds' unit
};

/// @brief The error of `estimate` against `truth` (p_target = T p_source both); the truth's
/// rotation is projected onto SO(3) first, as ground-truth files are only nearly orthonormal.
PoseError poseError(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth);

/// @brief Registration success: RE below `max_rotation_deg` and TE below `max_translation`.
struct SuccessRule {
  double max_rotation_deg = 15.0;
  double max_translation = 0.3;

  /// 3DMatch's rule as the DGR paper uses it: 15 deg, 30 cm.
  static SuccessRule threeDMatch() { return {15.0, 0.3}; }
  /// KITTI's rule as the DGR paper uses it: 5 deg, 60 cm.
  static SuccessRule kitti() { return {5.0, 0.6}; }
  /// 3DMatch's rule at any scale: 15 deg and `voxels` working voxels (6: 30 cm at 5 cm).
  static SuccessRule inVoxels(double voxel_size, double voxels = 6.0) { return {15.0, voxels * voxel_size}; }

  bool accepts(const PoseError& e) const
  {
    return e.rotation_deg < max_rotation_deg && e.translation < max_translation;
  }
};

} // namespace evaluation
} // namespace pcl_dgr

PCL_DGR_API_END
