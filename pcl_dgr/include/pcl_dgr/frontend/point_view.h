#pragma once
/// @file Points read in place as plain arrays: the registration core takes a PCL cloud, an Eigen
/// matrix or a caller's own buffer alike, without copying it.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/types.h>

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief `size` triplets of floats, `stride` floats apart (3 for packed x, y, z; a PCL point
/// type's size in floats for a pcl::PointCloud).
struct PointView {
  const float* data = nullptr;
  std::size_t stride = 3;
  std::size_t size = 0;

  bool empty() const { return size == 0; }
  Eigen::Map<const Eigen::Vector3f> operator[](std::size_t i) const
  {
    return Eigen::Map<const Eigen::Vector3f>(data + i * stride);
  }
  bool isFinite(std::size_t i) const
  {
    const float* p = data + i * stride;
    return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
  }
};

/// @brief Packed points (Eigen::Vector3f is three floats).
inline PointView viewOf(const std::vector<Eigen::Vector3f>& points)
{
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "Vector3f must be packed");
  return {points.empty() ? nullptr : points.front().data(), 3, points.size()};
}

/// @brief x, y, z of a PCL cloud, in place.
template <typename PointT>
PointView pointsOf(const pcl::PointCloud<PointT>& cloud)
{
  static_assert(sizeof(PointT) % sizeof(float) == 0, "PCL point types are whole floats");
  return {cloud.empty() ? nullptr : &cloud[0].x, sizeof(PointT) / sizeof(float), cloud.size()};
}

/// @brief normal_x, normal_y, normal_z of a PCL cloud in place; empty for point types without them.
template <typename PointT>
PointView normalsOf(const pcl::PointCloud<PointT>& cloud)
{
  if constexpr (pcl::traits::has_normal_v<PointT>)
    return {cloud.empty() ? nullptr : &cloud[0].normal_x, sizeof(PointT) / sizeof(float), cloud.size()};
  else
    return {nullptr, 3, 0};
}

/// @brief The points at `indices` (all when null), copied in that order.
inline std::vector<Eigen::Vector3f> gather(const PointView& view, const pcl::Indices* indices = nullptr)
{
  const std::size_t n = indices ? indices->size() : view.size;
  std::vector<Eigen::Vector3f> out(n);
  for (std::size_t k = 0; k < n; ++k)
    out[k] = view[indices ? static_cast<std::size_t>((*indices)[k]) : k];
  return out;
}

} // namespace frontend
} // namespace pcl_dgr

PCL_DGR_API_END
