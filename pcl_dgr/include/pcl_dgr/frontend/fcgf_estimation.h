#pragma once
/// @file pcl::FCGFEstimation: FCGF descriptors as a pcl::Feature, from the model shipped in the
/// library or one the caller loads.

#include <pcl_dgr/frontend/fcgf_features.h>
#include <pcl_dgr/frontend/fcgf_signature.h>

#include <pcl/features/feature.h>

#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl {

/// @brief Fully convolutional geometric features (Choy, Park, Koltun, ICCV 2019) per point.
///
/// The search surface (the input cloud unless setSearchSurface() gives another) is voxelised at
/// the voxel size, as DGR voxelises (one point per voxel), and the 3D network describes every voxel
/// at once; each input point (or each point of setIndices()) gets the descriptor of its voxel,
/// NaN when its voxel holds no surface point (then `output.is_dense` is false). Unlike most PCL
/// features it needs no radius or k: its receptive field is the network's. Both clouds of a pair
/// must be described at the same voxel size, the one registration then works at.
template <typename PointInT, typename PointOutT = pcl::FCGFSignature32>
class FCGFEstimation : public Feature<PointInT, PointOutT> {
public:
  using Ptr = shared_ptr<FCGFEstimation<PointInT, PointOutT>>;
  using ConstPtr = shared_ptr<const FCGFEstimation<PointInT, PointOutT>>;
  using PointCloudOut = typename Feature<PointInT, PointOutT>::PointCloudOut;

  /// @brief Uses the model shipped in the library (see hasEmbeddedModel()).
  FCGFEstimation();

  /// @brief Voxel size in metres (default: the model's training voxel, 5 cm).
  void setVoxelSize(double voxel_size) { voxel_size_ = voxel_size; }
  double getVoxelSize() const { return voxel_size_; }

  /// @brief A network of the caller's (pcl_dgr::frontend::FcgfNetwork::load()).
  void setModel(const pcl_dgr::frontend::FcgfNetwork::Ptr& network);
  const pcl_dgr::frontend::FcgfNetwork::Ptr& getModel() const { return network_; }
  /// @brief True when this build ships a model.
  static bool hasEmbeddedModel() { return static_cast<bool>(pcl_dgr::frontend::FcgfNetwork::embedded()); }

protected:
  using Feature<PointInT, PointOutT>::feature_name_;
  using Feature<PointInT, PointOutT>::input_;
  using Feature<PointInT, PointOutT>::indices_;
  using Feature<PointInT, PointOutT>::surface_;
  using Feature<PointInT, PointOutT>::fake_surface_;

  /// @brief The base's checks without its radius-or-k requirement.
  bool initCompute() override;
  void computeFeature(PointCloudOut& output) override;

private:
  double voxel_size_ = 0.05;
  pcl_dgr::frontend::FcgfNetwork::Ptr network_;
};

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_dgr/frontend/impl/fcgf_estimation.hpp>
#else
extern template class PCL_DGR_INSTANTIATION pcl::FCGFEstimation<pcl::PointXYZ, pcl::FCGFSignature32>;
extern template class PCL_DGR_INSTANTIATION pcl::FCGFEstimation<pcl::PointXYZI, pcl::FCGFSignature32>;
extern template class PCL_DGR_INSTANTIATION pcl::FCGFEstimation<pcl::PointXYZRGB, pcl::FCGFSignature32>;
extern template class PCL_DGR_INSTANTIATION pcl::FCGFEstimation<pcl::PointNormal, pcl::FCGFSignature32>;
#endif

PCL_DGR_API_END
