#pragma once
/// @file DGR's front end for one cloud: voxel downsampling and FPFH, as pcl::DGRRegistration runs
/// it. Training builds its correspondences through the same function so that the network sees
/// exactly what inference gives it.

#include <pcl_dgr/frontend/fcgf_features.h>
#include <pcl_dgr/frontend/feature_matching.h>
#include <pcl_dgr/frontend/fpfh_features.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <sstream>
#include <string>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief Settings of the front end (from DGRParameters::frontEndOptions()).
struct FrontEndOptions {
  double voxel_size = 0.05;
  Descriptor descriptor = Descriptor::Fpfh;
  double normal_radius_factor = 2.0;
  double feature_radius_factor = 5.0;
  bool downsample = true;
  NormalOrientation orientation = NormalOrientation::Neighbourhood;
  bool use_input_normals = false;
  bool mutual = false;
  MatchSearch match_search = MatchSearch::Auto;
  float match_approximate_eps = 2.0f;
  bool exclude_dominant_plane = false;
  double dominant_plane_distance_factor = 1.0;
  unsigned int threads = 0;
  /// The FCGF model when descriptor is Fcgf; null: the one shipped in the library.
  FcgfNetwork::Ptr fcgf;

  /// @brief The FCGF model prepareCloud() uses: fcgf, else the shipped one (null when neither).
  FcgfNetwork::Ptr fcgfNetwork() const { return fcgf ? fcgf : FcgfNetwork::embedded(); }
  FpfhOptions fpfh() const
  {
    FpfhOptions o;
    o.normal_radius = normal_radius_factor * voxel_size;
    o.feature_radius = feature_radius_factor * voxel_size;
    o.orientation = orientation;
    o.use_input_normals = use_input_normals;
    o.threads = threads;
    return o;
  }
  /// @brief Every setting that changes the correspondences, as text (stamps training caches).
  std::string signature() const
  {
    std::ostringstream s;
    s.precision(9);
    s << "voxel=" << voxel_size << " normal_radius=" << normal_radius_factor
      << " feature_radius=" << feature_radius_factor << " downsample=" << downsample
      << " orientation=" << toString(orientation) << " input_normals=" << use_input_normals << " mutual=" << mutual;
    // Only when changed, so that caches stamped before these settings existed stay valid.
    if (match_search != MatchSearch::Auto || match_approximate_eps != 2.0f)
      s << " match_search=" << static_cast<int>(match_search) << " match_eps=" << match_approximate_eps;
    if (exclude_dominant_plane)
      s << " exclude_dominant_plane=" << dominant_plane_distance_factor;
    if (descriptor == Descriptor::Fcgf) {
      const FcgfNetwork::Ptr model = fcgfNetwork();
      s << " descriptor=fcgf:";
      if (model)
        s << std::hex << model->checksum() << std::dec;
      else
        s << "none";
    }
    return s.str();
  }
  MatchOptions matching() const
  {
    MatchOptions o;
    o.mutual = mutual;
    o.search = match_search;
    o.approximate_eps = match_approximate_eps;
    return o;
  }
};

/// @brief One cloud after the front end.
template <typename PointT>
struct FrontEndCloud {
  pcl::Indices kept;                                   ///< input indices of the voxel points
  typename pcl::PointCloud<PointT>::Ptr voxels;        ///< the kept points
  pcl::PointCloud<pcl::FPFHSignature33>::Ptr features; ///< FPFH only (null with FCGF)
  FeatureMatrix descriptors;
  std::vector<char> valid;
};

/// @brief Indices of the finite points of a cloud (the selection when downsampling is off).
template <typename PointT>
pcl::Indices finiteIndices(const pcl::PointCloud<PointT>& cloud);

/// @brief Voxelises (or keeps the finite points) and describes a cloud.
template <typename PointT>
FrontEndCloud<PointT> prepareCloud(const typename pcl::PointCloud<PointT>::ConstPtr& cloud,
                                   const FrontEndOptions& options);

} // namespace frontend
} // namespace pcl_dgr

#include <pcl_dgr/frontend/impl/front_end.hpp>

PCL_DGR_API_END
