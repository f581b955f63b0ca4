#include <pcl_dgr/core/point_to_point_icp.h>

#include <pcl_dgr/core/radius_grid.h>
#include <pcl_dgr/core/weighted_procrustes.h>

#include <cmath>
#include <vector>

namespace pcl_dgr {
namespace core {

namespace {

struct Matches {
  std::vector<int> target;  // -1 where no target lies within the distance
  double fitness = 0.0, rmse = 0.0;
  int count = 0;
};

Matches match(const Eigen::Matrix3Xd& source, const RadiusGrid& grid, const RigidTransform& T)
{
  const Eigen::Index n = source.cols();
  Matches m;
  m.target.assign(static_cast<std::size_t>(n), -1);
  std::vector<double> d2(static_cast<std::size_t>(n), 0.0);
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < n; ++i)
    m.target[static_cast<std::size_t>(i)] = grid.nearest(T.apply(source.col(i)), &d2[static_cast<std::size_t>(i)]);
  double sse = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    if (m.target[static_cast<std::size_t>(i)] >= 0) {
      ++m.count;
      sse += d2[static_cast<std::size_t>(i)];
    }
  m.fitness = n ? static_cast<double>(m.count) / n : 0.0;
  m.rmse = m.count ? std::sqrt(sse / m.count) : 0.0;
  return m;
}

} // namespace

IcpResult pointToPointIcp(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                          const RigidTransform& initial, const IcpOptions& options)
{
  IcpResult result;
  result.transform = initial;
  if (source.cols() == 0 || target.cols() == 0 || !(options.max_correspondence_distance > 0.0))
    return result;
  const RadiusGrid grid(target, options.max_correspondence_distance);
  Matches m = match(source, grid, result.transform);
  result.fitness = m.fitness;
  result.inlier_rmse = m.rmse;
  result.ok = m.count >= 3;
  for (int it = 0; it < options.max_iterations && m.count >= 3; ++it) {
    Eigen::Matrix3Xd xs(3, m.count), ys(3, m.count);
    int k = 0;
    for (Eigen::Index i = 0; i < source.cols(); ++i) {
      const int j = m.target[static_cast<std::size_t>(i)];
      if (j < 0)
        continue;
      xs.col(k) = source.col(i);
      ys.col(k) = target.col(j);
      ++k;
    }
    const ProcrustesResult fit = weightedProcrustes(xs, ys, Eigen::VectorXd::Ones(m.count));
    if (!fit.ok())
      break;
    result.transform = fit.transform;
    result.iterations = it + 1;
    const Matches next = match(source, grid, result.transform);
    const bool converged = std::abs(next.fitness - m.fitness) < options.fitness_change &&
                           std::abs(next.rmse - m.rmse) < options.rmse_change;
    m = next;
    result.fitness = m.fitness;
    result.inlier_rmse = m.rmse;
    if (converged)
      break;
  }
  return result;
}

} // namespace core
} // namespace pcl_dgr
