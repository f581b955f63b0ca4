#include <pcl_dgr/core/disjoint_consensus_safeguard.h>
#include <pcl_dgr/core/radius_grid.h>
#include <pcl_dgr/core/random.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>

namespace pcl_dgr {
namespace core {

SafeguardOutcome disjointConsensusSafeguard(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                            const std::vector<float>* weights, const Eigen::Matrix3Xd& source_points,
                                            const Eigen::Matrix3Xd& target_points,
                                            const DisjointConsensusOptions& options)
{
  SafeguardOutcome best;
  best.method = "disjoint_consensus_ransac";
  // The landing is counted on a grid of the target, which a given score does not need.
  std::unique_ptr<RadiusGrid> grid;
  if (!options.score)
    grid = std::make_unique<RadiusGrid>(target_points, options.landing_threshold);
  Eigen::Matrix3Xd ranking = source_points;
  if (options.max_ranking_points > 0 && source_points.cols() > options.max_ranking_points) {
    const Eigen::Index m = options.max_ranking_points;
    ranking.resize(3, m);
    for (Eigen::Index j = 0; j < m; ++j)
      ranking.col(j) = source_points.col(j * source_points.cols() / m);
  }
  const double thr2 = options.ransac.inlier_threshold * options.ransac.inlier_threshold;
  std::vector<int> remaining;
  for (Eigen::Index j = 0; j < source.cols(); ++j) {
    bool explained = false;
    for (const RigidTransform& pose : options.found)
      explained = explained || (pose.apply(source.col(j)) - target.col(j)).squaredNorm() < thr2;
    if (!explained)
      remaining.push_back(static_cast<int>(j));
  }
  RansacOptions ro = options.ransac;
  ro.refine_on_inliers = true; // a 3-point pose is too rough to rank by landing
  double best_landed = -std::numeric_limits<double>::infinity();
  const int first_search = options.found.empty() ? 0 : 1;
  for (int search = first_search; search <= options.alternatives; ++search) {
    const Eigen::Index n = static_cast<Eigen::Index>(remaining.size());
    if (n < std::max(ro.sample_size, options.min_inliers))
      break;
    Eigen::Matrix3Xd xs(3, n), ys(3, n);
    std::vector<float> ws;
    for (Eigen::Index j = 0; j < n; ++j) {
      xs.col(j) = source.col(remaining[static_cast<std::size_t>(j)]);
      ys.col(j) = target.col(remaining[static_cast<std::size_t>(j)]);
    }
    if (weights)
      for (const int i : remaining)
        ws.push_back((*weights)[static_cast<std::size_t>(i)]);
    ro.seed =
        search == 0 ? options.ransac.seed : CounterRng(options.ransac.seed, static_cast<std::uint64_t>(search)).next();
    const RansacResult r = correspondenceRansac(xs, ys, ro, weights ? &ws : nullptr);
    best.hypotheses += r.hypotheses_generated;
    if (!r.ok || r.num_inliers < options.min_inliers)
      break;
    // A group as large as the first is found by as many hypotheses as found the first; the
    // searches for smaller ones, on what is left, would otherwise run to the cap.
    if (search == first_search)
      ro.max_hypotheses = std::max(1, std::min(ro.max_hypotheses, std::max(ro.min_hypotheses, r.hypotheses_generated)));
    RigidTransform pose = r.transform;
    const bool screened_out = options.score && std::isfinite(options.min_score_to_refine) &&
                              options.score(pose) < options.min_score_to_refine;
    if (!screened_out) {
      if (options.icp.max_iterations > 0) {
        const IcpResult icp = pointToPointIcp(ranking, target_points, pose, options.icp);
        if (icp.ok)
          pose = icp.transform;
      }
      double landed = 0;
      if (options.score) {
        landed = options.score(pose);
      } else {
        RadiusGrid::Cursor cursor;
        for (Eigen::Index k = 0; k < ranking.cols(); ++k)
          landed += grid->nearest(pose.apply(ranking.col(k)), cursor) >= 0;
      }
      if (landed > best_landed) {
        best_landed = landed;
        best.ok = true;
        best.transform = pose;
      }
    }
    // What this search's pose explains (as RANSAC left it) is out of the next search.
    std::vector<int> rest;
    for (Eigen::Index j = 0; j < n; ++j)
      if ((r.transform.apply(xs.col(j)) - ys.col(j)).squaredNorm() >= thr2)
        rest.push_back(remaining[static_cast<std::size_t>(j)]);
    remaining.swap(rest);
  }
  if (!best.ok) {
    best.message = "RANSAC found no pose supported by enough correspondences (and worth refining)";
    return best;
  }
  for (Eigen::Index k = 0; k < source.cols(); ++k)
    best.num_inliers += (best.transform.apply(source.col(k)) - target.col(k)).squaredNorm() < thr2;
  best.fitness = source.cols() > 0 ? static_cast<double>(best.num_inliers) / static_cast<double>(source.cols()) : 0.0;
  return best;
}

} // namespace core
} // namespace pcl_dgr
