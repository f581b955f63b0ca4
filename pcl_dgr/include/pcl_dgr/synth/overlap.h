#pragma once
/// @file Spatial hash of a point cloud and the overlap ratio of a registration pair.

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

/// @brief Uniform-grid spatial hash over a fixed point set (open addressing, cells sorted by key,
/// so the layout does not depend on the platform's hash functions). Radius queries are exact
/// for radii up to the cell size.
class PointGrid {
public:
  PointGrid() = default;
  /// @brief Indexes `points` with cubic cells of edge `cell` (metres).
  PointGrid(const std::vector<Eigen::Vector3f>& points, double cell);

  /// @brief True when some point lies within `radius` (<= cell) of q.
  bool hasNeighbour(const Eigen::Vector3f& q, float radius) const;
  /// @brief Distance to the nearest point if it is within `max_radius` (<= cell), else +infinity.
  float nearestDistance(const Eigen::Vector3f& q, float max_radius) const;
  /// @brief Number of indexed points.
  std::size_t size() const { return points_.size(); }
  /// @brief Edge length of the cells.
  double cell() const { return cell_; }

private:
  template <class F>
  void visit(const Eigen::Vector3f& q, float radius, F&& f) const;
  std::int64_t find(std::uint64_t key) const;

  double cell_ = 0.025;
  float inv_cell_ = 40.0f;
  std::vector<Eigen::Vector3f> points_; ///< sorted by cell
  std::vector<std::uint64_t> keys_;     ///< open-addressing table: cell key, ~0 = empty
  std::vector<std::uint32_t> begin_, end_;
  std::uint64_t mask_ = 0;
};

/// @brief Overlap ratio of a pair: the fraction of source points that, moved by T
/// (p_tgt = T p_src), lie within `threshold` of a target point. With stride > 1 only every
/// stride-th source point is tested (an unbiased estimate).
double computeOverlap(const std::vector<Eigen::Vector3f>& source, const PointGrid& target, const Eigen::Matrix4d& T,
                      double threshold, std::size_t stride = 1);

/// @brief Convenience overload that indexes the target itself.
double computeOverlap(const std::vector<Eigen::Vector3f>& source, const std::vector<Eigen::Vector3f>& target,
                      const Eigen::Matrix4d& T, double threshold);

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
