#pragma once
/// @file FPFH descriptors for the default DGR front end, computed on the voxelised cloud with one
/// neighbourhood search (RadiusNeighbourhoods) instead of PCL's three sorted k-d tree searches.

#include <pcl_dgr/frontend/feature_matching.h>
#include <pcl_dgr/frontend/radius_neighbourhoods.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <vector>

namespace pcl_dgr {
namespace frontend {

/// @brief How the sign of the normals is decided before FPFH, which depends on it.
enum class NormalOrientation {
  /// No orientation: each pair feature is computed with both normals turned toward the other
  /// point of the pair, so the descriptor does not depend on any normal's sign, nor on the frame
  /// the cloud is given in. The default (see docs/architecture.md, "Frame invariance").
  SignInvariant,
  /// Toward the cloud's `sensor_origin_` (PCL's NormalEstimation convention; the origin unless
  /// set), then PCL's FPFH. Right for a cloud in its sensor frame, wrong once the cloud is moved
  /// (pcl::transformPointCloud does not move sensor_origin_).
  SensorOrigin
};

const char* toString(NormalOrientation orientation);

/// @brief Settings of the FPFH front end (radii in metres; the PointDSC/SC2-PCR recipe at 5 cm:
/// normals 0.10 m, FPFH 0.25 m).
struct FpfhOptions {
  double normal_radius = 0.10;
  double feature_radius = 0.25;
  /// Threads for the parallel loops (0: the OpenMP setting).
  unsigned int threads = 0;
  NormalOrientation orientation = NormalOrientation::SignInvariant;
  /// Use the cloud's own normals when the point type has them and all are finite; they are used
  /// as given (oriented by the user), with PCL's signed FPFH.
  bool use_input_normals = false;

  static FpfhOptions forVoxelSize(double voxel_size)
  {
    FpfhOptions o;
    o.normal_radius = 2.0 * voxel_size;
    o.feature_radius = 5.0 * voxel_size;
    return o;
  }
};

/// @brief The three pair features of PCL's computePairFeatures (Rusu 2009): theta (f1, angle in
/// [-pi, pi]), alpha (f2) and phi (f3), for points p1, p2 with unit normals n1, n2. A degenerate
/// pair (coincident points, or a normal along the line) gives zeros, as PCL's FPFH bins it.
/// With `sign_invariant`, both normals are first turned toward the other point of the pair.
void fpfhPairFeatures(const Eigen::Vector3f& p1, Eigen::Vector3f n1, const Eigen::Vector3f& p2, Eigen::Vector3f n2,
                      bool sign_invariant, float& f1, float& f2, float& f3);

/// @brief FPFH (33 bins, each third summing to 100) of every point from its neighbourhood within
/// the feature radius, with PCL's conventions: SPFH increments 100 / (k - 1), neighbours weighted
/// by 1 / squared distance, the point's own SPFH not added. Points without a normal or with an
/// empty histogram get an all-NaN row and `valid[i] = 0`.
FeatureMatrix fpfhDescriptors(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                              const RadiusNeighbourhoods& neighbourhoods, bool sign_invariant,
                              std::vector<char>* valid = nullptr);

/// @brief FPFH of every point of `cloud` (normals estimated on the cloud itself and oriented as
/// `options.orientation` says). Points without a usable normal get an all-NaN histogram.
/// @param descriptors optional: the same descriptors as a FeatureMatrix
/// @param valid set to 1 for points whose descriptor is usable
template <typename PointT>
pcl::PointCloud<pcl::FPFHSignature33>::Ptr computeFpfh(const typename pcl::PointCloud<PointT>::ConstPtr& cloud,
                                                       const FpfhOptions& options, std::vector<char>* valid = nullptr,
                                                       FeatureMatrix* descriptors = nullptr);

} // namespace frontend
} // namespace pcl_dgr
