#pragma once
/// @file Fixed-radius neighbourhoods of every point of a cloud, found once on a hash grid and kept
/// in one compressed array: the normals, the SPFH and the FPFH passes of the front end all read
/// them, instead of three sorted k-d tree searches per point.

#include <Eigen/Core>

#include <cstdint>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief For every point, the points within `radius` (itself included), with squared distances.
///
/// Each list is partitioned: the points within `inner_radius` come first (so a smaller radius is a
/// prefix of the list), then the others. Within each part the order is the grid's scan order, which
/// depends only on the points, so every result is deterministic and independent of the thread
/// count; the *set* of neighbours does not depend on the frame the cloud is given in, only the order
/// (sums over a neighbourhood may then differ by float rounding).
class RadiusNeighbourhoods {
public:
  /// @param points finite points (non-finite points get an empty neighbourhood)
  /// @param radius neighbourhood radius (> 0), the larger one
  /// @param inner_radius radius of the prefix (0 < inner_radius <= radius)
  /// @throws std::invalid_argument for non-positive radii or coordinates beyond 2^40 radii
  RadiusNeighbourhoods(const std::vector<Eigen::Vector3f>& points, float radius, float inner_radius);

  std::size_t numPoints() const { return begin_.size() - 1; }
  /// @brief Number of neighbours of point i within the radius.
  int size(std::size_t i) const { return static_cast<int>(begin_[i + 1] - begin_[i]); }
  /// @brief Number of neighbours of point i within the inner radius (a prefix of the list).
  int innerSize(std::size_t i) const { return inner_[i]; }
  const int* indices(std::size_t i) const { return index_.data() + begin_[i]; }
  const float* squaredDistances(std::size_t i) const { return squared_distance_.data() + begin_[i]; }
  /// @brief Total number of stored neighbours (memory: 8 bytes each).
  std::size_t totalSize() const { return index_.size(); }

private:
  std::vector<std::uint64_t> begin_;
  std::vector<int> inner_;
  std::vector<int> index_;
  std::vector<float> squared_distance_;
};

} // namespace frontend
} // namespace pcl_dgr

PCL_DGR_API_END
