#pragma once

#include <pcl/console/print.h>

namespace pcl {
namespace registration {

template <typename PointSource, typename PointTarget, typename Scalar>
void WeightedProcrustesEstimation<PointSource, PointTarget, Scalar>::solve(const Eigen::Matrix3Xd& source,
                                                                           const Eigen::Matrix3Xd& target,
                                                                           const Eigen::VectorXd& weights,
                                                                           Matrix4& transformation_matrix) const
{
  const pcl_dgr::core::ProcrustesResult r = pcl_dgr::core::weightedProcrustes(source, target, weights);
  last_status_ = r.status;
  transformation_matrix.setIdentity();
  if (!r.ok()) {
    PCL_ERROR("[pcl::registration::WeightedProcrustesEstimation] %s; returning the identity.\n",
              pcl_dgr::core::toString(r.status));
    return;
  }
  transformation_matrix = r.transform.matrix().template cast<Scalar>();
}

template <typename PointSource, typename PointTarget, typename Scalar>
bool WeightedProcrustesEstimation<PointSource, PointTarget, Scalar>::weightsFor(std::size_t n, Eigen::VectorXd& w) const
{
  if (weights_.empty()) {
    w = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(n));
    return true;
  }
  if (weights_.size() != n) {
    PCL_ERROR("[pcl::registration::WeightedProcrustesEstimation] %zu weights set for %zu point pairs; returning the "
              "identity.\n",
              weights_.size(), n);
    last_status_ = pcl_dgr::core::ProcrustesStatus::SizeMismatch;
    return false;
  }
  w = Eigen::Map<const Eigen::VectorXd>(weights_.data(), static_cast<Eigen::Index>(n));
  return true;
}

template <typename PointSource, typename PointTarget, typename Scalar>
void WeightedProcrustesEstimation<PointSource, PointTarget, Scalar>::estimateRigidTransformation(
    const pcl::PointCloud<PointSource>& cloud_src, const pcl::PointCloud<PointTarget>& cloud_tgt,
    Matrix4& transformation_matrix) const
{
  transformation_matrix.setIdentity();
  if (cloud_src.size() != cloud_tgt.size()) {
    PCL_ERROR("[pcl::registration::WeightedProcrustesEstimation] source (%zu) and target (%zu) differ in size.\n",
              cloud_src.size(), cloud_tgt.size());
    last_status_ = pcl_dgr::core::ProcrustesStatus::SizeMismatch;
    return;
  }
  const std::size_t n = cloud_src.size();
  Eigen::Matrix3Xd s(3, n), t(3, n);
  for (std::size_t i = 0; i < n; ++i) {
    s.col(i) = cloud_src[i].getVector3fMap().template cast<double>();
    t.col(i) = cloud_tgt[i].getVector3fMap().template cast<double>();
  }
  Eigen::VectorXd w;
  if (weightsFor(n, w))
    solve(s, t, w, transformation_matrix);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void WeightedProcrustesEstimation<PointSource, PointTarget, Scalar>::estimateRigidTransformation(
    const pcl::PointCloud<PointSource>& cloud_src, const pcl::Indices& indices_src,
    const pcl::PointCloud<PointTarget>& cloud_tgt, Matrix4& transformation_matrix) const
{
  // As in PCL: the target cloud is already ordered like indices_src.
  transformation_matrix.setIdentity();
  if (indices_src.size() != cloud_tgt.size()) {
    PCL_ERROR("[pcl::registration::WeightedProcrustesEstimation] %zu source indices for %zu target points.\n",
              indices_src.size(), cloud_tgt.size());
    last_status_ = pcl_dgr::core::ProcrustesStatus::SizeMismatch;
    return;
  }
  pcl::Indices all(cloud_tgt.size());
  for (std::size_t i = 0; i < all.size(); ++i)
    all[i] = static_cast<pcl::index_t>(i);
  estimateRigidTransformation(cloud_src, indices_src, cloud_tgt, all, transformation_matrix);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void WeightedProcrustesEstimation<PointSource, PointTarget, Scalar>::estimateRigidTransformation(
    const pcl::PointCloud<PointSource>& cloud_src, const pcl::Indices& indices_src,
    const pcl::PointCloud<PointTarget>& cloud_tgt, const pcl::Indices& indices_tgt,
    Matrix4& transformation_matrix) const
{
  transformation_matrix.setIdentity();
  if (indices_src.size() != indices_tgt.size()) {
    PCL_ERROR("[pcl::registration::WeightedProcrustesEstimation] %zu source and %zu target indices.\n",
              indices_src.size(), indices_tgt.size());
    last_status_ = pcl_dgr::core::ProcrustesStatus::SizeMismatch;
    return;
  }
  const std::size_t n = indices_src.size();
  Eigen::Matrix3Xd s(3, n), t(3, n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto is = indices_src[i], it = indices_tgt[i];
    if (is < 0 || static_cast<std::size_t>(is) >= cloud_src.size() || it < 0 ||
        static_cast<std::size_t>(it) >= cloud_tgt.size()) {
      PCL_ERROR("[pcl::registration::WeightedProcrustesEstimation] index out of range.\n");
      last_status_ = pcl_dgr::core::ProcrustesStatus::SizeMismatch;
      return;
    }
    s.col(i) = cloud_src[is].getVector3fMap().template cast<double>();
    t.col(i) = cloud_tgt[it].getVector3fMap().template cast<double>();
  }
  Eigen::VectorXd w;
  if (weightsFor(n, w))
    solve(s, t, w, transformation_matrix);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void WeightedProcrustesEstimation<PointSource, PointTarget, Scalar>::estimateRigidTransformation(
    const pcl::PointCloud<PointSource>& cloud_src, const pcl::PointCloud<PointTarget>& cloud_tgt,
    const pcl::Correspondences& correspondences, Matrix4& transformation_matrix) const
{
  transformation_matrix.setIdentity();
  const std::size_t n = correspondences.size();
  Eigen::Matrix3Xd s(3, n), t(3, n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& c = correspondences[i];
    if (c.index_query < 0 || static_cast<std::size_t>(c.index_query) >= cloud_src.size() || c.index_match < 0 ||
        static_cast<std::size_t>(c.index_match) >= cloud_tgt.size()) {
      PCL_ERROR("[pcl::registration::WeightedProcrustesEstimation] correspondence %zu is out of range.\n", i);
      last_status_ = pcl_dgr::core::ProcrustesStatus::SizeMismatch;
      return;
    }
    s.col(i) = cloud_src[c.index_query].getVector3fMap().template cast<double>();
    t.col(i) = cloud_tgt[c.index_match].getVector3fMap().template cast<double>();
  }
  Eigen::VectorXd w;
  if (!weights_.empty() || !use_correspondence_weights_) {
    if (!weightsFor(n, w))
      return;
  } else {
    w.resize(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i)
      w[static_cast<Eigen::Index>(i)] = correspondences[i].weight;
  }
  solve(s, t, w, transformation_matrix);
}

template <typename PointSource, typename PointTarget, typename Scalar>
void WeightedProcrustesEstimation<PointSource, PointTarget, Scalar>::estimateRigidTransformation(
    const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const Eigen::VectorXd& weights,
    Matrix4& transformation_matrix) const
{
  solve(source, target, weights, transformation_matrix);
}

} // namespace registration
} // namespace pcl
