#include <pcl_dgr/core/point_to_point_icp.h>

#include <pcl_dgr/core/radius_grid.h>
#include <pcl_dgr/core/weighted_procrustes.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace pcl_dgr {
namespace core {

namespace {

struct Matches {
  std::vector<int> target; // -1 where no target lies within the distance
  double fitness = 0.0, rmse = 0.0;
  int count = 0;
};

// `order`: the source points in the cell order of the grid under the level's initial pose; the pose
// moves little from one iteration to the next, so each thread's share stays cell-coherent.
// `previous`: the last iteration's matches (or null), which bound each point's search.
Matches match(const Eigen::Matrix3Xd& source, const RadiusGrid& grid, const RigidTransform& T,
              const std::vector<int>& order, const Matches* previous)
{
  const Eigen::Index n = source.cols();
  Matches m;
  m.target.assign(static_cast<std::size_t>(n), -1);
  std::vector<double> d2(static_cast<std::size_t>(n), 0.0);
#pragma omp parallel
  {
    RadiusGrid::Cursor cursor;
#pragma omp for schedule(static)
    for (Eigen::Index k = 0; k < n; ++k) {
      const auto i = static_cast<std::size_t>(order[static_cast<std::size_t>(k)]);
      const int known = previous ? previous->target[i] : -1;
      m.target[i] = grid.nearest(T.apply(source.col(static_cast<Eigen::Index>(i))), known, cursor, &d2[i]);
    }
  }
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

IcpResult pointToPointIcp(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const RigidTransform& initial,
                          const IcpOptions& options)
{
  IcpResult result;
  result.transform = initial;
  if (source.cols() == 0 || target.cols() == 0 || !(options.max_correspondence_distance > 0.0))
    return result;
  const RadiusGrid grid(target, options.max_correspondence_distance);
  Eigen::Matrix3Xd moved(3, source.cols());
  for (Eigen::Index i = 0; i < source.cols(); ++i)
    moved.col(i) = initial.apply(source.col(i));
  const std::vector<int> order = grid.cellOrder(moved);
  Matches m = match(source, grid, result.transform, order, nullptr);
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = lo;
  if (source.allFinite()) {
    lo = source.rowwise().minCoeff();
    hi = source.rowwise().maxCoeff();
  }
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
    // A rigid map's largest displacement over a box is at one of its corners.
    double motion = 0.0;
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                              (corner & 4) ? hi.z() : lo.z());
      motion = std::max(motion, (fit.transform.apply(p) - result.transform.apply(p)).norm());
    }
    result.transform = fit.transform;
    result.iterations = it + 1;

    const Matches next = match(source, grid, result.transform, order, &m);
    const bool converged = std::abs(next.fitness - m.fitness) < options.fitness_change &&
                           std::abs(next.rmse - m.rmse) < options.rmse_change;
    m = next;
    result.fitness = m.fitness;
    result.inlier_rmse = m.rmse;
    if (converged || motion < options.min_point_motion)
      break;
  }
  return result;
}

} // namespace core
} // namespace pcl_dgr
