#pragma once

#include <pcl_dgr/frontend/fcgf_estimation.h>
#include <pcl_dgr/frontend/voxel_downsample.h>

#include <pcl/common/point_tests.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace pcl {

template <typename PointInT, typename PointOutT>
FCGFEstimation<PointInT, PointOutT>::FCGFEstimation() : network_(pcl_dgr::frontend::FcgfNetwork::embedded())
{
  feature_name_ = "FCGFEstimation";
}

template <typename PointInT, typename PointOutT>
void FCGFEstimation<PointInT, PointOutT>::setModel(const pcl_dgr::frontend::FcgfNetwork::Ptr& network)
{
  network_ = network;
}

template <typename PointInT, typename PointOutT>
bool FCGFEstimation<PointInT, PointOutT>::initCompute()
{
  if (!PCLBase<PointInT>::initCompute()) {
    PCL_ERROR("[pcl::%s::initCompute] Init failed.\n", feature_name_.c_str());
    return false;
  }
  if (input_->empty()) {
    PCL_ERROR("[pcl::%s::compute] input_ is empty!\n", feature_name_.c_str());
    this->deinitCompute();
    return false;
  }
  if (!surface_) {
    fake_surface_ = true;
    surface_ = input_;
  }
  if (!network_) {
    PCL_ERROR("[pcl::%s::compute] no model: this build ships none, give one with setModel()\n", feature_name_.c_str());
    this->deinitCompute();
    return false;
  }
  if (!(voxel_size_ > 0.0) || !std::isfinite(voxel_size_)) {
    PCL_ERROR("[pcl::%s::compute] the voxel size must be positive, got %g\n", feature_name_.c_str(), voxel_size_);
    this->deinitCompute();
    return false;
  }
  return true;
}

template <typename PointInT, typename PointOutT>
void FCGFEstimation<PointInT, PointOutT>::computeFeature(PointCloudOut& output)
{
  constexpr int kDims = static_cast<int>(sizeof(PointOutT::histogram) / sizeof(float));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  output.is_dense = true;
  const auto setInvalid = [&](PointOutT& out) {
    for (int d = 0; d < kDims; ++d)
      out.histogram[d] = nan;
    output.is_dense = false;
  };
  if (network_->dimensions() != kDims) {
    PCL_ERROR("[pcl::%s::compute] the model gives %d-d descriptors, the output type holds %d\n", feature_name_.c_str(),
              network_->dimensions(), kDims);
    for (auto& p : output.points)
      setInvalid(p);
    return;
  }
  // The surface's voxels, as DGR's front end keeps them: the first finite point of each.
  const pcl::Indices kept = pcl_dgr::frontend::voxelDownsampleIndices(*surface_, voxel_size_);
  std::vector<Eigen::Vector3f> voxels;
  voxels.reserve(kept.size());
  for (const auto i : kept)
    voxels.push_back((*surface_)[static_cast<std::size_t>(i)].getVector3fMap());
  if (voxels.empty()) { // no finite surface point: no query has a voxel
    for (auto& p : output.points)
      setInvalid(p);
    return;
  }
  // One tensor of the surface's voxels: described at once, and looked up for every query point.
  pcl_dgr::frontend::VoxelTensor surface_voxels;
  pcl_dgr::frontend::FeatureMatrix descriptors; // one row per tensor row
  try {
    surface_voxels = pcl_dgr::frontend::buildVoxelTensor(voxels, voxel_size_);
    descriptors = network_->describe(surface_voxels);
  } catch (const std::exception& e) {
    PCL_ERROR("[pcl::%s::compute] %s\n", feature_name_.c_str(), e.what());
    for (auto& p : output.points)
      setInvalid(p);
    return;
  }
  const pcl_dgr::sparse::CoordinateSet& cells = surface_voxels.tensor.coordinates();
  for (std::size_t k = 0; k < indices_->size(); ++k) {
    const PointInT& q = (*input_)[static_cast<std::size_t>((*indices_)[k])];
    PointOutT& out = output[k];
    std::int64_t cell_row = -1;
    if (pcl::isFinite(q)) {
      std::int32_t c[3];
      bool in_range = true;
      for (int d = 0; d < 3; ++d) {
        const double f = std::floor(static_cast<double>(q.data[d]) / voxel_size_);
        in_range = in_range && std::abs(f) <= pcl_dgr::sparse::kMaxAbsCoordinate;
        c[d] = in_range ? static_cast<std::int32_t>(f) : 0;
      }
      cell_row = in_range ? cells.find(c) : -1;
    }
    if (cell_row < 0) {
      setInvalid(out);
      continue;
    }
    for (int d = 0; d < kDims; ++d)
      out.histogram[d] = descriptors(cell_row, d);
  }
}

} // namespace pcl

#define PCL_INSTANTIATE_FCGFEstimation(T, OutT) template class PCL_DGR_INSTANTIATION pcl::FCGFEstimation<T, OutT>;
