#pragma once
/// @file Nearest neighbour within a fixed radius on a hash grid of cell size = radius: exact, and
/// O(1) per query for the bounded-distance searches ICP and fitness need.

#include <Eigen/Core>

#include <cstdint>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief Exact nearest neighbour among points within `radius` of a query.
///
/// Points are stored cell by cell in one array. Cells are indexed densely over the bounding box
/// when it holds few enough cells (the usual case: a scan at the ICP radius), else by an
/// open-addressing table. A query visits its own cell first and then only those of the 26
/// neighbours that can still hold a point closer than the best so far.
class RadiusGrid {
public:
  RadiusGrid(const Eigen::Matrix3Xd& points, double radius);

  /// @brief Index of the nearest point within the radius, or -1; `squared_distance` receives its
  /// squared distance. Ties go to the lower index.
  int nearest(const Eigen::Vector3d& query, double* squared_distance = nullptr) const;

  double radius() const { return radius_; }

private:
  struct Cell {
    std::int64_t x = 0, y = 0, z = 0;
    bool operator==(const Cell& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Slot {
    Cell cell;
    std::uint32_t begin = 0, end = 0; ///< range in points_/indices_; begin == end: empty slot
  };
  struct Range {
    std::uint32_t begin = 0, end = 0;
  };
  static std::uint64_t hash(const Cell& c);
  Range find(const Cell& c) const;

  double radius_;
  // Dense index: cell (x, y, z) of the box [lo, lo + size) has the points [offsets_[k], offsets_[k + 1]).
  bool dense_ = false;
  Cell lo_, size_;
  std::vector<std::uint32_t> offsets_;
  // Sparse index otherwise.
  std::vector<Slot> slots_;            ///< power-of-two open-addressing table
  std::uint64_t mask_ = 0;
  std::vector<Eigen::Vector3d> points_; ///< grouped by cell, in input order within a cell
  std::vector<int> indices_;            ///< input index of each stored point
};

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
