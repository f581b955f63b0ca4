#pragma once
/// @file Fusion of consecutive depth frames into one fragment cloud.

#include <pcl_dgr/synth/sensor.h>

#include <Eigen/Core>

#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

/// @brief How frames are fused.
enum class FusionMethod {
  /// Projective TSDF on a sparse voxel grid, then every voxel with |tsdf| < surface_band and
  /// weight >= min_weight becomes a point at the voxel position: exactly the recipe of the
  /// 3DMatch fragments (6 mm voxels, 5-voxel truncation, band 0.2), so the points lie on a grid,
  /// about two voxels thick, as in the real data.
  Tsdf,
  /// Mean of the measurements in each voxel: cheaper, one layer, off-grid points.
  VoxelAverage
};

/// @brief Parameters of the fusion.
struct FusionParams {
  FusionMethod method = FusionMethod::Tsdf;
  double voxel_size = 0.006; ///< grid of the fused cloud (3DMatch: 6 mm)
  double truncation = 0.0;   ///< TSDF truncation distance; 0 = 5 voxels
  double surface_band = 0.2; ///< |tsdf| threshold (in units of the truncation) for output points
  double min_weight = 1.0;   ///< observations a voxel needs to be output
  double max_depth = 3.5;    ///< measurements beyond this depth are ignored
};

/// @brief Fuses depth frames into a cloud in the reference frame.
/// @param frames depth images (all with the same intrinsics `camera`)
/// @param frame_to_reference for each frame, the pose that maps its camera coordinates into the
///        reference frame (the identity for the reference frame itself)
/// The result is deterministic and independent of the thread count.
std::vector<Eigen::Vector3f> fuseFrames(const std::vector<DepthFrame>& frames,
                                        const std::vector<Eigen::Matrix4d>& frame_to_reference,
                                        const CameraIntrinsics& camera, const FusionParams& params);

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
