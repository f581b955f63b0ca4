#pragma once
/// @file pcl::registration::CorrespondenceRejectorConvNet6D: DGR's learned 6D inlier network as a
/// PCL correspondence rejector, and as DGRRegistration's weighting stage.

#include <pcl_dgr/core/inlier_network.h>
#include <pcl_dgr/core/inlier_weighting.h>

#include <pcl/point_cloud.h>
#include <pcl/registration/correspondence_rejection.h>

#include <memory>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl {
namespace registration {

/** \brief Scores correspondences with DGR's 6D sparse convolutional network and keeps the likely
 * inliers.
 *
 * Each correspondence (p in the source, q in the target) becomes the 6D point
 * [floor(p / v), floor(q / v)] at voxel size v; the network predicts its inlier probability.
 * getCorrespondences() returns the correspondences whose probability is at least the inlier
 * threshold, unchanged: their `distance` keeps PCL's meaning (pcl::Correspondence stores `weight`
 * in the same place, so writing a probability there would turn it into a distance for the next
 * rejector of the chain). The probabilities are returned beside them: getWeights() for every
 * input correspondence, getRemainingWeights() for the kept ones, in their order.
 *
 * Usable on its own in a PCL pipeline (then followed by TransformationEstimationSVD, or by
 * WeightedProcrustesEstimation with setWeights(getRemainingWeights())), and as the weighting stage
 * of pcl::DGRRegistration (it is a pcl_dgr::core::InlierWeighting; DGR passes its own points and
 * voxel size).
 *
 * The default constructor loads the trained model shipped inside the library.
 *
 * \author pcl_dgr developers
 * \ingroup registration
 */
template <typename PointT>
class CorrespondenceRejectorConvNet6D : public CorrespondenceRejector, public pcl_dgr::core::InlierWeighting {
public:
  using Ptr = shared_ptr<CorrespondenceRejectorConvNet6D<PointT>>;
  using ConstPtr = shared_ptr<const CorrespondenceRejectorConvNet6D<PointT>>;
  using PointCloud = pcl::PointCloud<PointT>;
  using PointCloudConstPtr = typename PointCloud::ConstPtr;

  /** \brief Uses the model shipped with the library. \throws pcl_dgr::ModelFileError if
   * this build has none. */
  CorrespondenceRejectorConvNet6D();
  /** \brief Loads a model file. \throws pcl_dgr::ModelFileError with the reason. */
  explicit CorrespondenceRejectorConvNet6D(const std::string& model_path);
  /** \brief Shares an already loaded network. */
  explicit CorrespondenceRejectorConvNet6D(pcl_dgr::core::InlierNetwork::Ptr network);

  /** \brief Loads another model file. \throws pcl_dgr::ModelFileError with the reason. */
  void setModel(const std::string& model_path);
  const pcl_dgr::core::InlierNetwork::Ptr& getNetwork() const { return network_; }

  void setInputSource(const PointCloudConstPtr& cloud) { source_ = cloud; }
  PointCloudConstPtr getInputSource() const { return source_; }
  void setInputTarget(const PointCloudConstPtr& cloud) { target_ = cloud; }
  PointCloudConstPtr getInputTarget() const { return target_; }

  /** \brief Voxel size of the 6D coordinates; by default the one the model was trained at. */
  void setVoxelSize(double voxel_size) { voxel_size_ = voxel_size; }
  double getVoxelSize() const;
  /** \brief Minimum probability of a kept correspondence (default 0.5). */
  void setInlierThreshold(float threshold) { threshold_ = threshold; }
  float getInlierThreshold() const { return threshold_; }

  /** \brief Probability of every input correspondence of the last rejection, in input order. */
  const std::vector<double>& getWeights() const { return weights_; }
  /** \brief Probability of every kept correspondence of the last rejection, in output order (for
   * WeightedProcrustesEstimation::setWeights()). */
  const std::vector<double>& getRemainingWeights() const { return remaining_weights_; }

  void getRemainingCorrespondences(const pcl::Correspondences& original, pcl::Correspondences& remaining) override;

  bool requiresSourcePoints() const override { return true; }
  bool requiresTargetPoints() const override { return true; }
  void setSourcePoints(pcl::PCLPointCloud2::ConstPtr cloud2) override;
  void setTargetPoints(pcl::PCLPointCloud2::ConstPtr cloud2) override;

  // pcl_dgr::core::InlierWeighting
  std::string name() const override { return "convnet6d"; }
  bool computeWeights(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, double voxel_size,
                      std::vector<float>& weights) override;
  double trainedVoxelSize() const override { return network_->metadata().voxel_size; }

protected:
  void applyRejection(pcl::Correspondences& correspondences) override
  {
    getRemainingCorrespondences(*input_correspondences_, correspondences);
  }

  pcl_dgr::core::InlierNetwork::Ptr network_;
  PointCloudConstPtr source_, target_;
  double voxel_size_ = 0.0; // 0: the model's
  float threshold_ = 0.5f;
  std::vector<double> weights_;
  std::vector<double> remaining_weights_;
};

} // namespace registration
} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_dgr/registration/impl/correspondence_rejection_convnet6d.hpp>
#else
#include <pcl/point_types.h>
extern template class PCL_DGR_INSTANTIATION pcl::registration::CorrespondenceRejectorConvNet6D<pcl::PointXYZ>;
extern template class PCL_DGR_INSTANTIATION pcl::registration::CorrespondenceRejectorConvNet6D<pcl::PointXYZI>;
extern template class PCL_DGR_INSTANTIATION pcl::registration::CorrespondenceRejectorConvNet6D<pcl::PointXYZRGB>;
extern template class PCL_DGR_INSTANTIATION pcl::registration::CorrespondenceRejectorConvNet6D<pcl::PointNormal>;
#endif

PCL_DGR_API_END
