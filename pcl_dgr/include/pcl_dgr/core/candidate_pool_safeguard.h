#pragma once
/// @file The safeguard SampleConsensusPrerejective's correspondence randomness asks for: RANSAC
/// over a pool of k candidate matches per source point, its poses ranked by how many source points
/// land on the target rather than by how many correspondences agree.

#include <pcl_dgr/core/dgr_solver.h>
#include <pcl_dgr/core/point_to_point_icp.h>

#include <Eigen/Core>

#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief Options of candidatePoolSafeguard().
struct CandidatePoolOptions {
  /// The sampling; max_hypotheses is the whole budget, split over the restarts, and the
  /// confidence stop is not used (a pool's inlier ratio says little about the chance of a better
  /// sample: the budget is spent, as SampleConsensusPrerejective spends its iterations).
  RansacOptions ransac;
  /// Independent restarts (at least one per 1000 hypotheses); each one's best pose is a candidate.
  int restarts = 8;
  /// A source point has landed when a target point lies within this distance (metres).
  double landing_threshold = 0.10;
  /// Each candidate is refined before it is ranked, so that a rough sample near the right pose
  /// is not beaten by a tighter one near a wrong pose (max_iterations 0: not refined).
  IcpOptions icp;
};

/// @brief Among k candidates per point most correspondences are wrong, so the count that agrees
/// with a pose ranks poses poorly; this ranks each restart's pose (refined) by the source points
/// that land on the target. Deterministic for options.ransac.seed, independent of the thread count.
/// @param pool_source, pool_target the candidate correspondences (column k <-> column k)
/// @param pool_weights optional guiding weight per candidate (see correspondenceRansac())
/// @param source_points, target_points the clouds the landing is counted on
SafeguardOutcome candidatePoolSafeguard(const Eigen::Matrix3Xd& pool_source, const Eigen::Matrix3Xd& pool_target,
                                        const std::vector<float>* pool_weights, const Eigen::Matrix3Xd& source_points,
                                        const Eigen::Matrix3Xd& target_points, const CandidatePoolOptions& options);

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
