#include <pcl_dgr/core/candidate_pool_safeguard.h>
#include <pcl_dgr/core/radius_grid.h>
#include <pcl_dgr/core/random.h>

#include <algorithm>
#include <utility>

namespace pcl_dgr {
namespace core {

SafeguardOutcome candidatePoolSafeguard(const Eigen::Matrix3Xd& pool_source, const Eigen::Matrix3Xd& pool_target,
                                        const std::vector<float>* pool_weights, const Eigen::Matrix3Xd& source_points,
                                        const Eigen::Matrix3Xd& target_points, const CandidatePoolOptions& options)
{
  const RadiusGrid grid(target_points, options.landing_threshold);
  const auto landed = [&](RigidTransform& pose) {
    if (options.icp.max_iterations > 0) {
      const IcpResult icp = pointToPointIcp(source_points, target_points, pose, options.icp);
      if (icp.ok)
        pose = icp.transform;
    }
    int n = 0;
    for (Eigen::Index k = 0; k < source_points.cols(); ++k)
      n += grid.nearest(pose.apply(source_points.col(k))) >= 0;
    return n;
  };
  RansacOptions ro = options.ransac;
  const int restarts = std::max(1, std::min(options.restarts, ro.max_hypotheses / 1000));
  ro.max_hypotheses = std::max(1, ro.max_hypotheses / restarts);
  ro.confidence = 1.0;
  SafeguardOutcome best;
  int best_landed = -1, hypotheses = 0;
  for (int r = 0; r < restarts; ++r) {
    ro.seed = CounterRng(options.ransac.seed, static_cast<std::uint64_t>(r)).next();
    SafeguardOutcome out = ransacSafeguard(pool_source, pool_target, ro, pool_weights);
    hypotheses += out.hypotheses;
    const int n = out.ok ? landed(out.transform) : -1;
    if (n > best_landed) {
      best_landed = n;
      best = std::move(out);
    }
  }
  best.hypotheses = hypotheses;
  best.method = "candidate_pool_ransac";
  return best;
}

} // namespace core
} // namespace pcl_dgr
