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
/// when it holds few enough cells (a scan at a coarse ICP radius), else in blocks of 4 x 4 x 4
/// cells, indexed densely inside a block and found through an open-addressing table of blocks: a
/// table of single cells measured 3x slower on a fine scan, every lookup a cache miss. A query
/// visits its own cell first and then only those of the 26 neighbours that can still hold a point
/// closer than the best so far.
class RadiusGrid {
  struct Cell {
    std::int64_t x = 0, y = 0, z = 0;
    bool operator==(const Cell& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Range {
    std::uint32_t begin = 0, end = 0;
  };

public:
  /// @brief A small cache of the cells the last queries looked up. Queries given cell by cell
  /// (see cellOrder()) through one cursor look most cells up once instead of once per query: on a
  /// fine scan, whose cells no dense index can hold, the lookups were most of ICP's time.
  class Cursor {
    friend class RadiusGrid;
    struct Entry {
      Cell cell;
      Range range;
      bool used = false;
    };
    Entry entries_[128]; ///< direct-mapped by cell
  };

  RadiusGrid(const Eigen::Matrix3Xd& points, double radius);

  /// @brief Index of the nearest point within the radius, or -1; `squared_distance` receives its
  /// squared distance. Ties go to the lower index.
  int nearest(const Eigen::Vector3d& query, double* squared_distance = nullptr) const;
  /// @brief The same answer, reusing the cursor's lookups when the query shares its cell.
  int nearest(const Eigen::Vector3d& query, Cursor& cursor, double* squared_distance = nullptr) const;
  /// @brief The same answer again, given `known`: the input index of a point that may lie near the
  /// query (ICP's previous answer), or -1. When it lies within the radius its distance bounds the
  /// search, so only the cells and points that could beat it are visited: after ICP's first
  /// iterations the pose moves by millimetres and most queries then visit one cell.
  int nearest(const Eigen::Vector3d& query, int known, Cursor& cursor, double* squared_distance = nullptr) const;

  /// @brief Indices of `queries` sorted by the grid cell they fall in (non-finite ones last), the
  /// order in which a cursor saves the most lookups.
  std::vector<int> cellOrder(const Eigen::Matrix3Xd& queries) const;

  double radius() const { return radius_; }

private:
  static constexpr std::uint32_t kNoBlock = 0xffffffffu;
  struct BlockSlot {
    Cell block;                       ///< cell / 4, rounded down
    std::uint32_t offsets = kNoBlock; ///< first of the block's 65 entries in block_offsets_
  };
  static std::uint64_t hash(const Cell& c);
  Range find(const Cell& c) const;
  /// Squared distance from the query to the lower and upper face of its cell, per axis.
  void faceGaps(const Eigen::Vector3d& query, const Cell& cell, double* below, double* above) const;
  /// The searches start from a best-so-far (`best` squared distance, `best_index`, -1 for none).
  int nearestDense(const Eigen::Vector3d& query, const Cell& cell, double best, int best_index,
                   double* squared_distance) const;
  template <typename Lookup>
  int nearestIn(const Eigen::Vector3d& query, const Cell& cell, Lookup&& lookup, double best, int best_index,
                double* squared_distance) const;
  int nearestWithCursor(const Eigen::Vector3d& query, Cursor& cursor, double best, int best_index,
                        double* squared_distance) const;

  double radius_;
  // Dense index: cell (x, y, z) of the box [lo, lo + size) has the points [offsets_[k], offsets_[k + 1]).
  bool dense_ = false;
  Cell lo_, size_;
  std::vector<std::uint32_t> offsets_;
  // Blocks otherwise: cell (x, y, z) of a block has the points [block_offsets_[o + l], block_offsets_[o + l + 1])
  // with l = ((z & 3) * 4 + (y & 3)) * 4 + (x & 3).
  std::vector<BlockSlot> blocks_; ///< power-of-two open-addressing table
  std::vector<std::uint32_t> block_offsets_;
  std::uint64_t mask_ = 0;
  std::vector<Eigen::Vector3d> points_;  ///< grouped by cell, in input order within a cell
  std::vector<int> indices_;             ///< input index of each stored point
  std::vector<std::uint32_t> stored_at_; ///< position in points_ of each input point (non-finite: none)
};

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
