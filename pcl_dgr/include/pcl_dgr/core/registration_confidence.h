#pragma once
/// @file How likely a registration is right, from what the run itself knows: a logistic model over
/// frame-invariant measurements of the final pose, calibrated on pairs of every scale none of which
/// the network saw (pcl_dgr_benchmark --fit-confidence; docs/training.md "Confidence model"). Two
/// calibrations: one where the network weighs clouds at the voxels it was trained at, one for poses
/// without its weights or on coarse clouds, whose measurements mean something else.

#include <pcl_dgr/core/rigid_transform.h>

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief Measurements of a final pose. Every one is invariant to a rigid motion of either cloud.
struct ConfidenceFeatures {
  static constexpr int kCount = 10;

  double inlier_ratio = 0.0;          ///< correspondences within the inlier threshold under the pose
  double log_inliers = 0.0;           ///< log(1 + their number)
  double fitness = 0.0;               ///< voxels of the source with a target voxel within the threshold
  double weighted_inlier_ratio = 0.0; ///< their share of the summed weights (inlier_ratio without weights)
  double log_weight_sum = 0.0;        ///< log(1 + sum of the clipped weights) (0 without weights)
  double constraint = 0.0;            ///< smallest eigenvalue of the normalised point-to-plane information
                                      ///< of the overlap: 0 when the overlap leaves a direction free (planes)
  double inlier_rmse = 1.0;           ///< RMSE of the overlap's distances / threshold
  double safeguard_path = 0.0;        ///< 1 when the safeguard produced the pose
  /// How many voxels the smaller cloud spans (DGRResult::voxels_across; entered as its log): on a
  /// coarse cloud the inlier threshold of two voxels covers a large part of it, and a wrong pose
  /// gathers inliers and overlap that a right one gathers on a fine cloud.
  double voxels_across = 0.0;
  double unweighted = 0.0; ///< 1 when no weighting stage weighed the correspondences

  /// @brief The model's inputs, in the order of names(): the fields, with `constraint` and
  /// `voxels_across` as their logs.
  /// The constraint spans orders of magnitude (1e-3 when a near-symmetric object turns almost
  /// freely about its axis, 0.1 on a well-pinned overlap), and what tells a pose that slides from
  /// one that holds is its ratio, not its difference.
  std::array<double, kCount> values() const;
  static std::array<const char*, kCount> names();
};

/// @brief confidence = sigmoid(intercept + sum_k coefficient_k x feature_k), and 0 when the overlap
/// leaves the pose undetermined.
struct ConfidenceModel {
  std::array<double, ConfidenceFeatures::kCount> coefficients{};
  double intercept = 0.0;
  /// Below this `constraint` a direction of motion is free (a plane on a plane, a long corridor):
  /// every slide along it fits as well, so no pose is right by evidence. The right poses of the
  /// calibration set all lie above 0.0017; a plane against a plane measures 1e-4.
  double degenerate_constraint = 1e-3;

  double predict(const ConfidenceFeatures& features) const;
  /// @brief The calibration of the shipped model with the default parameters, for poses weighed by
  /// the network on clouds at least DGRParameters::confidence.min_voxels_across voxels across
  /// (its coefficients of voxels_across and unweighted are 0: that set holds no other).
  static ConfidenceModel defaultModel();
  /// @brief The calibration for every other pose: without the network's weights (outside its
  /// gate, or with no weighting stage), or on coarser clouds.
  static ConfidenceModel outOfDomainModel();
  /// @brief The calibration on LiDAR scans of streets at 30 cm voxels (DGRParameters::outdoor()):
  /// there the same measurements mean something else (a scan's own ground and far rings make a
  /// right pose's inlier ratio a third of a room's), and the indoor model left two thirds of the
  /// right poses unconverged.
  static ConfidenceModel outdoorModel();
  /// @brief C++ initialiser text of this model (what --fit-confidence prints).
  std::string toCode() const;
};

/// @brief Measures a final pose on the voxelised clouds.
/// @param source_voxels, target_voxels all voxel points (3 x N), the source in its own frame
/// @param target_normals unit normals of the target voxels (sign irrelevant; NaN: unknown)
/// @param corr_source, corr_target the putative correspondences' points (source in its own frame)
/// @param weights clipped weights per correspondence (empty without a weighting stage)
/// @param threshold inlier threshold (metres)
/// @param voxels_across how many voxels the smaller cloud spans
ConfidenceFeatures measureConfidenceFeatures(const Eigen::Matrix3Xd& source_voxels,
                                             const Eigen::Matrix3Xd& target_voxels,
                                             const std::vector<Eigen::Vector3f>& target_normals,
                                             const Eigen::Matrix3Xd& corr_source, const Eigen::Matrix3Xd& corr_target,
                                             const std::vector<float>& weights, const RigidTransform& pose,
                                             double threshold, bool safeguard_path, double voxels_across);

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
