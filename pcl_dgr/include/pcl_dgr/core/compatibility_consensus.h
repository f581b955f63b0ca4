#pragma once
/// @file Consensus by pairwise rigid compatibility (second-order spatial compatibility, after
/// SC2-PCR, Chen et al. CVPR 2022): two correspondences are compatible when a rigid motion can
/// map both, i.e. the distance between their source points equals the distance between their
/// target points. At 1-5 % inliers a random sample of three is rarely all inliers, but the inliers
/// form a large mutually compatible group, and a seed's neighbours in that group are found
/// directly rather than waited for.

#include <pcl_dgr/core/rigid_transform.h>

#include <Eigen/Core>

#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief Options of compatibilityConsensus().
struct CompatibilityConsensusOptions {
  /// Residual threshold of an inlier, and the tolerance of compatibility: correspondences i, j
  /// are compatible when | |x_i - x_j| - |y_i - y_j| | < inlier_threshold (metres).
  double inlier_threshold = 0.10;
  /// Compatibility tolerance when other than inlier_threshold (0: inlier_threshold).
  double compatibility_tolerance = 0.0;
  /// Correspondences the compatibility graph is built on: the heaviest by weight when weights are
  /// given, else evenly spaced ones (the cost is quadratic in this number).
  int max_candidates = 1000;
  /// Seeds tried, the candidates closing the most compatible triangles first; a candidate already
  /// in an earlier seed's group is not a seed of its own (non-maximum suppression).
  int max_seeds = 100;
  /// Each seed's group: the seed and the compatible candidates sharing the most compatible
  /// neighbours with it (second-order compatibility).
  int group_size = 30;
  /// The seeds' poses with the highest truncatedScore() are refit by least squares on all their
  /// inliers among every correspondence, up to refine_iterations times each.
  int refined_hypotheses = 10;
  int refine_iterations = 3;
};

/// @brief Outcome of compatibilityConsensus().
struct CompatibilityConsensusResult {
  bool ok = false; ///< some seed gave a pose with at least three inliers
  RigidTransform transform;
  int num_inliers = 0; ///< correspondences within inlier_threshold under transform
  double score = 0.0;  ///< sum over the inliers of 1 - r^2 / threshold^2 (see truncatedScore())
  int candidates = 0;
  int seeds = 0;
};

/// @brief The best pose over the seeds' groups, ranked by truncatedScore() over every
/// correspondence. Deterministic, independent of the number of OpenMP threads.
/// @param weights optional weight per correspondence; only chooses the candidates
CompatibilityConsensusResult compatibilityConsensus(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                                    const CompatibilityConsensusOptions& options = {},
                                                    const std::vector<float>* weights = nullptr);

/// @brief sum_i max(0, 1 - r_i^2 / threshold^2) with r_i = |T x_i - y_i|: an inlier counts for
/// less the farther it lies, so that a tight group outranks a larger loose one (a wrong pose
/// gathers its support from residuals spread evenly below the threshold).
double truncatedScore(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const RigidTransform& transform,
                      double threshold, int* num_inliers = nullptr);

/// @brief Least-squares refits of `transform` on its inliers (residual below `threshold`) among
/// the correspondences, up to `iterations` times while truncatedScore() rises; the pose a
/// seed's group ends with, and the form a competing pose is compared in.
RigidTransform refineOnInliers(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                               const RigidTransform& transform, double threshold, int iterations,
                               double* score = nullptr, int* num_inliers = nullptr);

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
