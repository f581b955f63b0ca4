#pragma once
/// @file What pcl::DGRRegistration::align() did, as a plain struct.

#include <pcl_dgr/core/dgr_solver.h>
#include <pcl_dgr/core/registration_confidence.h>

#include <pcl/correspondence.h>

#include <Eigen/Core>

#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {

/// The path that produced a pose (DGR, safeguard, guess or none), under the library's namespace.
using RegistrationPath = core::RegistrationPath;

/// @brief Everything a caller may want to read after align().
struct DGRResult {
  bool converged = false;
  core::RegistrationPath path = core::RegistrationPath::None;
  Eigen::Matrix4d transformation = Eigen::Matrix4d::Identity(); ///< p_target = T p_source
  std::string message;                                          ///< why this path, or what failed
  /// The pose found was not trusted and one of DGRParameters::safeguard.second_opinion's
  /// alternatives, trusted clearly more, replaced it (path Safeguard, unless an initial guess won).
  bool second_opinion = false;

  /// The working voxel: DGRParameters::voxel_size, or the one read off the clouds when it is 0.
  double voxel_size = 0.0;
  std::size_t num_source_points = 0; ///< after voxel downsampling at the working voxel
  std::size_t num_target_points = 0;
  /// Voxel size at which the pose was found and the correspondences, inliers, fitness and
  /// confidence are measured: voxel_size, or the network's own for finer voxels (coarse_to_fine).
  double global_voxel_size = 0.0;
  /// The voxel read off the clouds (what voxel_size = 0 would use); 0 when it cannot be read.
  double automatic_voxel_size = 0.0;
  /// The smaller cloud's size (frontend::CloudScale::size of its voxels, so not of how densely
  /// its points were sampled) in voxels of global_voxel_size: the network is used only within
  /// DGRParameters::weighting.network_min_voxels_across .. network_max_voxels_across.
  double voxels_across = 0.0;
  /// Putative correspondences; index_query/index_match are indices into the *input* clouds and
  /// `weight` holds phi(w) (0 when no weighting ran).
  pcl::Correspondences correspondences;
  std::vector<float> weights; ///< phi(w) per correspondence (empty without weights)
  std::string weighting;      ///< name of the weighting stage
  double weight_sum = 0.0;
  int num_valid_weights = 0;

  std::string safeguard_method; ///< set when the safeguard ran
  int safeguard_inliers = 0;
  int safeguard_hypotheses = 0; ///< hypotheses the safeguard generated, when it ran
  int refinement_iterations = 0;
  int icp_iterations = 0; ///< over every ICP level (coarse_to_fine: the global one and the fine ones)
  bool icp_converged = false;

  /// Correspondences within the RANSAC threshold after the final pose (hasConverged() needs
  /// DGRParameters::confidence.min_support_inliers of them).
  int support_inliers = 0;
  /// Fraction of correspondences within the RANSAC threshold after the final pose.
  double inlier_ratio = 0.0;
  /// Fraction of downsampled source points with a target point within that threshold after the
  /// final pose: the overlap the pose explains, higher is better (Open3D's "fitness"; not
  /// pcl::Registration::getFitnessScore(), a mean squared distance where lower is better).
  double overlap = 0.0;
  /// Probability that the pose is right (RE < 15 deg, TE < 6 working voxels: 30 cm at 5 cm), from
  /// DGRParameters::confidence.model over `confidence_features` when the network weighed the
  /// correspondences on clouds at least confidence_min_voxels_across voxels across, else from
  /// out_of_domain_confidence_model; `converged` requires confidence >= DGRParameters::confidence.min_confidence.
  double confidence = 0.0;
  core::ConfidenceFeatures confidence_features;

  /// The inlier threshold of `inliers` and of DGRParameters::confidence.inlier_fraction, in metres.
  double inlier_threshold = 0.0;
  /// Source points (of setIndices() when given) whose nearest target point lies within
  /// `inlier_threshold` under the pose: counted here only when the guess competed or an inlier
  /// fraction was asked (`inliers_counted`); pcl::DGRRegistration::getInliers() counts them on demand.
  pcl::Indices inliers;
  bool inliers_counted = false;

  core::StageTimings timings; ///< seconds per stage, in execution order
};

} // namespace pcl_dgr

PCL_DGR_API_END
