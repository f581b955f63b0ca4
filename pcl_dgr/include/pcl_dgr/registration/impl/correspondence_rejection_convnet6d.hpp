#pragma once

#include <pcl_dgr/registration/correspondence_rejection_convnet6d.h>
#include <pcl_dgr/registration/default_weighting.h>

#include <pcl/conversions.h>
#include <pcl/console/print.h>

namespace pcl {
namespace registration {

template <typename PointT>
CorrespondenceRejectorConvNet6D<PointT>::CorrespondenceRejectorConvNet6D()
    : CorrespondenceRejectorConvNet6D(pcl_dgr::defaultInlierNetwork())
{}

template <typename PointT>
CorrespondenceRejectorConvNet6D<PointT>::CorrespondenceRejectorConvNet6D(const std::string& model_path)
    : CorrespondenceRejectorConvNet6D(pcl_dgr::core::InlierNetwork::load(model_path))
{}

template <typename PointT>
CorrespondenceRejectorConvNet6D<PointT>::CorrespondenceRejectorConvNet6D(pcl_dgr::core::InlierNetwork::Ptr network)
    : network_(std::move(network))
{
  rejection_name_ = "CorrespondenceRejectorConvNet6D";
  if (!network_)
    throw pcl_dgr::sparse::ModelFileError("CorrespondenceRejectorConvNet6D: no network");
}

template <typename PointT>
void CorrespondenceRejectorConvNet6D<PointT>::setModel(const std::string& model_path)
{
  network_ = pcl_dgr::core::InlierNetwork::load(model_path);
}

template <typename PointT>
double CorrespondenceRejectorConvNet6D<PointT>::getVoxelSize() const
{
  return voxel_size_ > 0.0 ? voxel_size_ : network_->metadata().voxel_size;
}

template <typename PointT>
void CorrespondenceRejectorConvNet6D<PointT>::setSourcePoints(pcl::PCLPointCloud2::ConstPtr cloud2)
{
  auto cloud = pcl::make_shared<PointCloud>();
  pcl::fromPCLPointCloud2(*cloud2, *cloud);
  setInputSource(cloud);
}

template <typename PointT>
void CorrespondenceRejectorConvNet6D<PointT>::setTargetPoints(pcl::PCLPointCloud2::ConstPtr cloud2)
{
  auto cloud = pcl::make_shared<PointCloud>();
  pcl::fromPCLPointCloud2(*cloud2, *cloud);
  setInputTarget(cloud);
}

template <typename PointT>
bool CorrespondenceRejectorConvNet6D<PointT>::computeWeights(const Eigen::Matrix3Xd& source,
                                                             const Eigen::Matrix3Xd& target, double voxel_size,
                                                             std::vector<float>& weights)
{
  weights = network_->probabilities(source, target, voxel_size);
  return true;
}

template <typename PointT>
void CorrespondenceRejectorConvNet6D<PointT>::getRemainingCorrespondences(const pcl::Correspondences& original,
                                                                          pcl::Correspondences& remaining)
{
  remaining.clear(); // PCL leaves the output untouched on empty input; we never do
  weights_.clear();
  remaining_weights_.clear();
  if (original.empty())
    return;
  if (!source_ || !target_) {
    PCL_ERROR("[pcl::registration::%s::getRemainingCorrespondences] no source or target cloud set.\n",
              getClassName().c_str());
    return;
  }
  Eigen::Matrix3Xd s(3, static_cast<Eigen::Index>(original.size())), t(3, static_cast<Eigen::Index>(original.size()));
  for (std::size_t i = 0; i < original.size(); ++i) {
    const auto& c = original[i];
    if (c.index_query < 0 || static_cast<std::size_t>(c.index_query) >= source_->size() || c.index_match < 0 ||
        static_cast<std::size_t>(c.index_match) >= target_->size()) {
      PCL_ERROR("[pcl::registration::%s::getRemainingCorrespondences] correspondence %zu is out of range.\n",
                getClassName().c_str(), i);
      return;
    }
    s.col(static_cast<Eigen::Index>(i)) = (*source_)[c.index_query].getVector3fMap().template cast<double>();
    t.col(static_cast<Eigen::Index>(i)) = (*target_)[c.index_match].getVector3fMap().template cast<double>();
  }
  if (!s.allFinite() || !t.allFinite()) {
    PCL_ERROR("[pcl::registration::%s::getRemainingCorrespondences] a correspondence has a non-finite point.\n",
              getClassName().c_str());
    return;
  }
  // Nothing may throw through PCL's rejection chain: a failure is reported and rejects everything.
  try {
    const std::vector<float> probabilities = network_->probabilities(s, t, getVoxelSize());
    weights_.assign(probabilities.begin(), probabilities.end());
  } catch (const std::exception& e) {
    weights_.clear();
    PCL_ERROR("[pcl::registration::%s::getRemainingCorrespondences] the network failed: %s\n", getClassName().c_str(),
              e.what());
    return;
  }
  for (std::size_t i = 0; i < original.size(); ++i)
    if (weights_[i] >= threshold_) {
      remaining.push_back(original[i]);
      remaining_weights_.push_back(weights_[i]);
    }
}

} // namespace registration
} // namespace pcl
