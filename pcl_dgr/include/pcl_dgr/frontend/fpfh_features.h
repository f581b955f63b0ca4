#pragma once
/// @file FPFH descriptors for the default DGR front end, computed on the voxelised cloud with one
/// neighbourhood search (RadiusNeighbourhoods) instead of PCL's three sorted k-d tree searches.

#include <pcl_dgr/frontend/feature_matching.h>
#include <pcl_dgr/frontend/point_view.h>
#include <pcl_dgr/frontend/radius_neighbourhoods.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief How the sign of the normals is decided before FPFH, which depends on it.
enum class NormalOrientation {
  /// Frame-free (the default): each normal points to the side of its tangent plane where its
  /// FPFH neighbourhood lies (n . sum_j (p_j - p) >= 0, the sign disambiguation of local reference
  /// frames such as SHOT's), and a pair whose normals are both nearly perpendicular to the line
  /// between the points (coplanar tangent planes, where that vote is weakest) has its second
  /// normal turned to agree with the first. Nothing depends on the frame the cloud is given in
  /// (docs/architecture.md, "Frame invariance").
  Neighbourhood,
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
  NormalOrientation orientation = NormalOrientation::Neighbourhood;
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
/// With `coplanar_rule`, when both normals are within kCoplanarCosine of perpendicular to the line
/// and point to opposite sides, the second is flipped first (NormalOrientation::Neighbourhood).
void fpfhPairFeatures(const Eigen::Vector3f& p1, Eigen::Vector3f n1, const Eigen::Vector3f& p2, Eigen::Vector3f n2,
                      bool coplanar_rule, float& f1, float& f2, float& f3);

/// @brief The bin (0-10) of theta = atan2(theta_y, theta_x) among FPFH's 11 equal bins of
/// [-pi, pi], found without atan2 (a monotone pseudo-angle against the bin edges); it differs from
/// floor((theta + pi) 11 / 2 pi) only within float rounding of an edge.
int fpfhThetaBin(float theta_y, float theta_x);
/// @brief |n . d| below which a pair counts as coplanar for the coplanar rule (about 6 degrees).
constexpr float kCoplanarCosine = 0.1f;

/// @brief Flips every normal toward the side of its tangent plane where its neighbourhood lies.
void orientTowardNeighbourhood(const std::vector<Eigen::Vector3f>& points, std::vector<Eigen::Vector3f>& normals,
                               const RadiusNeighbourhoods& neighbourhoods);

/// @brief FPFH (33 bins, each third summing to 100) of every point from its neighbourhood within
/// the feature radius, with PCL's conventions: SPFH increments 100 / (k - 1), neighbours weighted
/// by 1 / squared distance, the point's own SPFH not added. Points without a normal or with an
/// empty histogram get an all-NaN row and `valid[i] = 0`.
FeatureMatrix fpfhDescriptors(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                              const RadiusNeighbourhoods& neighbourhoods, bool coplanar_rule,
                              std::vector<char>* valid = nullptr);

/// @brief FPFH of every point (normals estimated on the points and oriented as
/// `options.orientation` says, toward `sensor_origin` for SensorOrigin; or, with
/// `options.use_input_normals`, the given ones when every one of them is finite and non-zero).
/// Rows without a usable descriptor are NaN and `valid[i] = 0`.
FeatureMatrix describeFpfh(const std::vector<Eigen::Vector3f>& points,
                           const std::vector<Eigen::Vector3f>* input_normals, const Eigen::Vector3f& sensor_origin,
                           const FpfhOptions& options, std::vector<char>* valid = nullptr,
                           std::vector<Eigen::Vector3f>* normals = nullptr);

/// @brief FPFH of every point of `cloud` (normals estimated on the cloud itself and oriented as
/// `options.orientation` says). Points without a usable normal get an all-NaN histogram.
/// @param valid set to 1 for points whose descriptor is usable
/// @param descriptors optional: the same descriptors as a FeatureMatrix
/// @param normals optional: the oriented unit normals used (NaN: none)
template <typename PointT>
pcl::PointCloud<pcl::FPFHSignature33>::Ptr computeFpfh(const typename pcl::PointCloud<PointT>::ConstPtr& cloud,
                                                       const FpfhOptions& options, std::vector<char>* valid = nullptr,
                                                       FeatureMatrix* descriptors = nullptr,
                                                       std::vector<Eigen::Vector3f>* normals = nullptr);

/// @brief Unoriented unit normals of every point from its neighbours within `radius` (NaN where
/// fewer than 3), as the FPFH front end estimates them.
std::vector<Eigen::Vector3f> voxelNormals(const std::vector<Eigen::Vector3f>& points, double radius);
template <typename PointT>
std::vector<Eigen::Vector3f> voxelNormals(const pcl::PointCloud<PointT>& cloud, double radius);

} // namespace frontend
} // namespace pcl_dgr

PCL_DGR_API_END
