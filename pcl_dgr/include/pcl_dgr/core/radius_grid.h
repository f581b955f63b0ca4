#pragma once
/// @file Nearest neighbour within a fixed radius on a hash grid of cell size = radius: exact, and
/// O(1) per query for the bounded-distance searches ICP and fitness need.

#include <Eigen/Core>

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace pcl_dgr {
namespace core {

/// @brief Exact nearest neighbour among points within `radius` of a query.
class RadiusGrid {
public:
  RadiusGrid(const Eigen::Matrix3Xd& points, double radius);

  /// @brief Index of the nearest point within the radius, or -1; `squared_distance` receives its
  /// squared distance. Ties go to the lower index.
  int nearest(const Eigen::Vector3d& query, double* squared_distance = nullptr) const;

  double radius() const { return radius_; }

private:
  struct Cell {
    std::int64_t x, y, z;
    bool operator==(const Cell& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct CellHash {
    std::size_t operator()(const Cell& c) const
    {
      std::uint64_t h = static_cast<std::uint64_t>(c.x) * 0x9E3779B97F4A7C15ull;
      h ^= static_cast<std::uint64_t>(c.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
      h ^= static_cast<std::uint64_t>(c.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
      return static_cast<std::size_t>(h);
    }
  };
  Cell cellOf(const Eigen::Vector3d& p) const;

  const Eigen::Matrix3Xd& points_;
  double radius_;
  std::unordered_map<Cell, std::vector<int>, CellHash> cells_;
};

} // namespace core
} // namespace pcl_dgr
