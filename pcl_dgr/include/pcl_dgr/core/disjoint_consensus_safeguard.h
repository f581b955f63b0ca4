#pragma once
/// @file A safeguard for scenes that repeat themselves: several RANSAC poses from disjoint
/// consensus sets, ranked by the source points that land on the target.
///
/// A street looks much the same turned end for end, or moved along itself by a few facades, and
/// FPFH on its walls matches both sides alike: the putative correspondences then hold several
/// consistent groups, and the largest is often the wrong one (on the synthetic streets, the poses
/// that flip the street or slide along it). The count of correspondences that agree cannot tell
/// them apart; how much of the whole source lands on the target under each pose can, as
/// SampleConsensusPrerejective ranks its poses.

#include <pcl_dgr/core/correspondence_ransac.h>
#include <pcl_dgr/core/dgr_solver.h>
#include <pcl_dgr/core/point_to_point_icp.h>

#include <Eigen/Core>

#include <functional>
#include <limits>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief Options of disjointConsensusSafeguard().
struct DisjointConsensusOptions {
  RansacOptions ransac; ///< each search's (its confidence stop included); refine_on_inliers is forced on
  /// Searches after the first, each on the correspondences that no earlier pose explains.
  int alternatives = 3;
  /// A search whose pose gathers fewer inliers than this stops the searching.
  int min_inliers = 10;
  /// A source point has landed when a target point lies within this distance (metres).
  double landing_threshold = 0.10;
  /// ICP on the clouds before a pose is ranked (max_iterations 0: ranked as RANSAC left it), so
  /// that a rough pose near the right one is not beaten by a tight one near a wrong one.
  IcpOptions icp;
  /// The landing (and that ICP) is measured on at most this many source points, evenly strided:
  /// a share needs a sample, not every point, and the cost of ranking stops growing with the
  /// cloud (0: all points).
  int max_ranking_points = 4000;
  /// When set, ranks the poses (after the ICP above) instead of the landing: higher is better.
  std::function<double(const RigidTransform&)> score;
  /// With `score`: a pose scoring below this as RANSAC left it is neither refined nor ranked. The
  /// ICP is most of a search's cost, and a pose far below the score it would need does not climb
  /// to it (-infinity: every pose is refined).
  double min_score_to_refine = -std::numeric_limits<double>::infinity();
  /// Poses found before: the correspondences they explain are out of every search, which then
  /// looks for `alternatives` other groups only (no first search), and they are not candidates.
  std::vector<RigidTransform> found;
};

/// @brief The first search is the default safeguard (correspondenceRansac, guided by `weights`
/// when given); each further one runs on what is left once the inliers of every earlier pose are
/// taken out, with at most the hypotheses the first search drew. The pose landing the most source
/// points wins (ties: the earlier search).
/// Deterministic for options.ransac.seed, independent of the thread count.
/// @param source, target the putative correspondences (column k <-> column k)
/// @param weights optional guiding weight per correspondence
/// @param source_points, target_points the clouds the landing is counted on
SafeguardOutcome disjointConsensusSafeguard(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                            const std::vector<float>* weights, const Eigen::Matrix3Xd& source_points,
                                            const Eigen::Matrix3Xd& target_points,
                                            const DisjointConsensusOptions& options);

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
