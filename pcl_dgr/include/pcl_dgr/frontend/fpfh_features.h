#pragma once
/// @file FPFH descriptors for the default DGR front end.

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <vector>

namespace pcl_dgr {
namespace frontend {

/// @brief Radii of the FPFH front end, as multiples of the voxel size (the PointDSC/SC2-PCR recipe
/// at 5 cm: normals 0.10 m, FPFH 0.25 m).
struct FpfhOptions {
  double normal_radius = 0.10;
  double feature_radius = 0.25;
  /// Threads for NormalEstimationOMP/FPFHEstimationOMP (0: all available).
  unsigned int threads = 0;
  /// Use the cloud's own normals when the point type has them and they are finite.
  bool use_input_normals = false;

  static FpfhOptions forVoxelSize(double voxel_size)
  {
    FpfhOptions o;
    o.normal_radius = 2.0 * voxel_size;
    o.feature_radius = 5.0 * voxel_size;
    return o;
  }
};

/// @brief FPFH of every point of `cloud` (normals estimated on the cloud itself and oriented towards
/// the origin, i.e. the sensor for fragments in their camera frame).
/// Points without a usable normal (too few neighbours) get an all-NaN histogram.
/// @param valid set to 1 for points whose descriptor is usable
template <typename PointT>
pcl::PointCloud<pcl::FPFHSignature33>::Ptr computeFpfh(const typename pcl::PointCloud<PointT>::ConstPtr& cloud,
                                                       const FpfhOptions& options, std::vector<char>* valid = nullptr);

} // namespace frontend
} // namespace pcl_dgr
