#pragma once
/// @file Voxel downsampling as DGR does it: the first point of each voxel, in input order.

#include <pcl_dgr/frontend/point_view.h>

#include <pcl/point_cloud.h>
#include <pcl/types.h>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief Indices of the first point (in input order) of every occupied voxel of size `voxel_size`,
/// with voxel index floor(p / voxel_size) computed in double precision. Unlike pcl::VoxelGrid it
/// keeps original points (not centroids), as the reference's sparse_quantize does, so the kept
/// coordinates are exact input coordinates. Non-finite points are skipped.
/// @throws std::invalid_argument if voxel_size is not positive.
pcl::Indices voxelDownsampleIndices(const PointView& points, double voxel_size);

template <typename PointT>
pcl::Indices voxelDownsampleIndices(const pcl::PointCloud<PointT>& cloud, double voxel_size)
{
  return voxelDownsampleIndices(pointsOf(cloud), voxel_size);
}

} // namespace frontend
} // namespace pcl_dgr


PCL_DGR_API_END
