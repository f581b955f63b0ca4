#pragma once
/// @file Errors of estimated fragment poses against ground truth: absolute trajectory error after
/// a rigid alignment of the positions (Sturm et al., IROS 2012), and relative pose errors.

#include <pcl_dgr/evaluation/pose_error.h>

#include <Eigen/Core>

#include <utility>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace evaluation {

/// @brief Absolute trajectory error of the positions t_k of the poses.
struct AbsoluteTrajectoryError {
  double rmse = 0.0; ///< metres, after the best rigid alignment (no scale)
  double mean = 0.0;
  double max = 0.0;
  std::vector<double> per_pose;                            ///< metres, in the order of the poses
  Eigen::Matrix4d alignment = Eigen::Matrix4d::Identity(); ///< maps the estimates onto the truth
};

/// @brief ATE over the poses with use[k] != 0 (all when `use` is empty); needs at least one pose
/// (with one or two the alignment is fixed by their positions only). @throws std::invalid_argument
/// on size mismatches.
AbsoluteTrajectoryError absoluteTrajectoryError(const std::vector<Eigen::Matrix4d>& estimated,
                                                const std::vector<Eigen::Matrix4d>& truth,
                                                const std::vector<char>& use = {});

/// @brief The error of the relative pose of (i, j): estimated T_i^{-1} T_j against the true one.
PoseError relativePoseError(const std::vector<Eigen::Matrix4d>& estimated, const std::vector<Eigen::Matrix4d>& truth,
                            int i, int j);


} // namespace evaluation
} // namespace pcl_dgr

PCL_DGR_API_END
