#pragma once

#include <pcl_dgr/frontend/voxel_key.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace pcl_dgr {
namespace frontend {

template <typename PointT>
pcl::Indices voxelDownsampleIndices(const pcl::PointCloud<PointT>& cloud, double voxel_size)
{
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size))
    throw std::invalid_argument("voxel size must be a positive number");
  pcl::Indices kept;
  VoxelSet seen(cloud.size() / 16 + 16);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      continue;
    const double sx = double(p.x) / voxel_size, sy = double(p.y) / voxel_size, sz = double(p.z) / voxel_size;
    if (std::abs(sx) > kMaxVoxelIndex || std::abs(sy) > kMaxVoxelIndex || std::abs(sz) > kMaxVoxelIndex)
      throw std::invalid_argument("point " + std::to_string(i) + " lies beyond the voxel grid at this voxel size (" +
                                  std::to_string(voxel_size) + " m)");
    const VoxelKey key = VoxelKey::of(sx, sy, sz);
    if (seen.insert(key))
      kept.push_back(static_cast<pcl::index_t>(i));
  }
  return kept;
}

} // namespace frontend
} // namespace pcl_dgr
