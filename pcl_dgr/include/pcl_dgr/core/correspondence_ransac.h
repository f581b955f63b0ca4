#pragma once
/// @file RANSAC over putative correspondences: DGR's safeguard (dgr-reference.md 1.10).

#include <pcl_dgr/core/rigid_transform.h>

#include <Eigen/Core>

#include <cstdint>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief Options of correspondence RANSAC. The defaults are the reference's safeguard
/// (80 000 hypotheses of 4 correspondences drawn with replacement, no pre-rejection, no refit),
/// except the threshold, which callers set to 2 x voxel size.
struct RansacOptions {
  double inlier_threshold = 0.10;
  int max_hypotheses = 80000;
  int sample_size = 4;
  /// Pre-rejection of a sample before it is scored (Open3D's edge-length checker): every pair of
  /// sampled correspondences must satisfy min(|x_a-x_b|, |y_a-y_b|) >= s * max(...). 0 disables it.
  double edge_length_similarity = 0.0;
  /// Stop once the probability of having missed a better all-inlier sample is below 1 - confidence
  /// (checked at block boundaries, so the result does not depend on the thread count). 1 disables it.
  double confidence = 1.0;
  /// Re-estimate the best hypothesis on all its inliers (least squares), repeated while it gains inliers.
  bool refine_on_inliers = false;
  /// With weights (correspondenceRansac's `weights`): the share of hypotheses whose sample is drawn
  /// uniformly; the others draw each correspondence with probability proportional to its weight.
  /// The uniform share keeps a confidently wrong weighting from locking the search out.
  double uniform_share = 0.25;
  /// With weights: a hypothesis scores (inliers + weight_score x the inliers' summed weight), so
  /// that the weighting breaks near-ties between poses. 0: the inlier count alone.
  double weight_score = 1.0;
  /// The confidence stop is not checked before this many hypotheses.
  int min_hypotheses = 0;
  /// With at least this many correspondences, a hypothesis is first counted on `pretest_size`
  /// evenly spaced ones and scored in full only if that count is within 3 binomial standard
  /// deviations of what would beat the best pose of the earlier blocks of hypotheses (a
  /// preemptive test: the cost per hypothesis stops growing with N). Below it, every hypothesis
  /// is scored in full, as before (0: never pre-test).
  int pretest_min_correspondences = 50000;
  int pretest_size = 2000;
  std::uint64_t seed = 0;
};

/// @brief Outcome of correspondence RANSAC.
struct RansacResult {
  bool ok = false; ///< a hypothesis with at least sample_size inliers was found
  RigidTransform transform;
  int num_inliers = 0;
  double fitness = 0.0;     ///< inlier fraction over all correspondences
  double inlier_rmse = 0.0; ///< RMSE of the inlier residuals (metres)
  double score = 0.0;       ///< inliers + weight_score x their weight (the inlier count without weights)
  int hypotheses_generated = 0;
  int hypotheses_scored = 0; ///< generated minus those pre-rejected
  std::vector<int> inliers;  ///< indices of the inlier correspondences of the best hypothesis
};

/// @brief Robustly fits a rigid transform to correspondences (column i of source <-> column i of
/// target). Deterministic for a given seed, independent of the number of OpenMP threads.
/// @param weights optional non-negative weight per correspondence (the network's inlier
/// probabilities): samples are drawn guided by them and hypotheses scored by the weight they
/// gather (RansacOptions::uniform_share, weight_score); null or all-zero: uniform, the reference.
RansacResult correspondenceRansac(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                  const RansacOptions& options = {}, const std::vector<float>* weights = nullptr);

/// @brief Outcome of weightedConsensus().
struct WeightedConsensusResult {
  bool ok = false;
  RigidTransform transform;
  double support = 0.0; ///< sum of the weights of the correspondences within the threshold
};

/// @brief The best of `hypotheses` rigid fits to `sample_size` correspondences drawn with
/// probability proportional to their weight, scored by the weight they gather within
/// `threshold`. When the weights put mass on more than one consistent group, a single weighted
/// least-squares fit blends them; this finds the heaviest group. Deterministic per seed.
WeightedConsensusResult weightedConsensus(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                          const Eigen::VectorXd& weights, double threshold, int hypotheses,
                                          int sample_size, std::uint64_t seed);

/// @brief Sum of the weights of the correspondences that `transform` maps within `threshold`.
double weightedSupport(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const Eigen::VectorXd& weights,
                       const RigidTransform& transform, double threshold);

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
