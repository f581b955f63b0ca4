#pragma once
/// @file The scale of a cloud read off its points, so that a caller who gives no voxel size still
/// gets a working one: objects at millimetres, rooms at centimetres, streets at decimetres.

#include <pcl_dgr/frontend/point_view.h>

#include <pcl/point_cloud.h>

#include <Eigen/Core>

#include <cmath>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief How finely and how widely a cloud is sampled.
struct CloudScale {
  /// The finest voxel at which the cloud still has about one point per voxel: the leaf of a cloud
  /// that went through a voxel grid, about 1.2x the point spacing of a raw scan (the surface
  /// area, read off the cells it occupies at a coarser size, divided by the number of points).
  double sampling_voxel = 0.0;
  /// Twice the median distance of the points from their centroid: the size of the part of the
  /// scene that holds most points (a room's walls, an object, the street around a LiDAR), robust
  /// to a few far returns.
  double size = 0.0;
  std::size_t num_points = 0; ///< finite points
};

/// @brief Measures a cloud's scale from its finite points (0 everywhere for fewer than 4).
/// Deterministic; linear in the number of points.
CloudScale measureCloudScale(const std::vector<Eigen::Vector3f>& points);

/// @brief The same, of the finite points among `view`'s.
inline CloudScale measureCloudScale(const PointView& view)
{
  std::vector<Eigen::Vector3f> points;
  points.reserve(view.size);
  for (std::size_t i = 0; i < view.size; ++i)
    if (view.isFinite(i))
      points.emplace_back(view[i]);
  return measureCloudScale(points);
}

template <typename PointT>
CloudScale measureCloudScale(const pcl::PointCloud<PointT>& cloud)
{
  return measureCloudScale(pointsOf(cloud));
}

/// @brief How the working voxel follows from the two clouds' scales.
struct VoxelChoice {
  /// The working voxel resolves the smaller cloud by at least this many voxels across its size
  /// (an object among clutter is the smaller one; FPFH's radius is 5 voxels).
  double voxels_across = 50.0;
  /// A learned stage's voxel (0: none): a choice within `snap_ratio` of it is moved onto it, so
  /// that data which would be voxelised near the network's training scale is voxelised at it.
  double preferred_voxel = 0.0;
  double snap_ratio = 1.5;
};

/// @brief max(the coarser sampling voxel, the smaller size / voxels_across), snapped to the
/// preferred voxel when within its ratio; 0 when either scale is unknown.
double chooseVoxelSize(const CloudScale& source, const CloudScale& target, const VoxelChoice& choice = {});

} // namespace frontend
} // namespace pcl_dgr

PCL_DGR_API_END
