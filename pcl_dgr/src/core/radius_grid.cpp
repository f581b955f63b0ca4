#include <pcl_dgr/core/radius_grid.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace pcl_dgr {
namespace core {

RadiusGrid::RadiusGrid(const Eigen::Matrix3Xd& points, double radius) : points_(points), radius_(radius)
{
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw std::invalid_argument("RadiusGrid: radius must be a positive number");
  cells_.reserve(static_cast<std::size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    if (points.col(i).allFinite())
      cells_[cellOf(points.col(i))].push_back(static_cast<int>(i));
}

RadiusGrid::Cell RadiusGrid::cellOf(const Eigen::Vector3d& p) const
{
  return {static_cast<std::int64_t>(std::floor(p.x() / radius_)), static_cast<std::int64_t>(std::floor(p.y() / radius_)),
          static_cast<std::int64_t>(std::floor(p.z() / radius_))};
}

int RadiusGrid::nearest(const Eigen::Vector3d& query, double* squared_distance) const
{
  if (!query.allFinite())
    return -1;
  const Cell c = cellOf(query);
  double best = radius_ * radius_;
  int best_index = -1;
  // Any point within the radius lies in one of the 27 cells around the query's cell.
  for (std::int64_t dx = -1; dx <= 1; ++dx)
    for (std::int64_t dy = -1; dy <= 1; ++dy)
      for (std::int64_t dz = -1; dz <= 1; ++dz) {
        const auto it = cells_.find({c.x + dx, c.y + dy, c.z + dz});
        if (it == cells_.end())
          continue;
        for (const int i : it->second) {
          const double d2 = (points_.col(i) - query).squaredNorm();
          if (d2 < best || (d2 == best && best_index >= 0 && i < best_index)) {
            best = d2;
            best_index = i;
          }
        }
      }
  if (best_index >= 0 && squared_distance)
    *squared_distance = best;
  return best_index;
}

} // namespace core
} // namespace pcl_dgr
