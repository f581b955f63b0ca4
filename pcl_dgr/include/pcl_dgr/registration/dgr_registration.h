#pragma once
/// @file pcl::DGRRegistration: Deep Global Registration as a pcl::Registration.

#include <pcl_dgr/core/inlier_weighting.h>
#include <pcl_dgr/registration/dgr_parameters.h>
#include <pcl_dgr/registration/dgr_result.h>

#include <pcl/point_types.h>
#include <pcl/registration/registration.h>

#include <memory>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl {

/** \brief Deep Global Registration (Choy, Dong, Koltun, CVPR 2020): a global, correspondence-based
 * registration that replaces SampleConsensusPrerejective.
 *
 * align() runs:
 *  1. voxel downsampling of source and target (first point per voxel, voxel size from the parameters);
 *  2. descriptors: FPFH by default, or the ones given with setSourceFeatures()/setTargetFeatures()
 *     (one per input point; any PCL descriptor type);
 *  3. putative correspondences by exact nearest neighbour in descriptor space (optionally mutual);
 *  4. a weight per correspondence from the weighting stage (setWeighting(): the learned 6D network
 *     pcl::registration::CorrespondenceRejectorConvNet6D, or none/uniform/oracle);
 *  5. phi(w) = w if w >= tau else 0; if the clipped weights sum to less than max(200, tau_s N) the
 *     safeguard (sample consensus) estimates the pose, else weighted Procrustes followed by robust
 *     refinement on SE(3);
 *  6. optionally point-to-point ICP on the downsampled clouds.
 *
 * hasConverged() is true only when a pose was estimated from enough support; getResult() says
 * which path produced it, and holds the weights, the correspondences, the time of every stage and
 * the fitness. A guess passed to align(output, guess) pre-transforms the source; the final
 * transformation includes it.
 *
 * Bad input (empty or all-NaN clouds, feature counts that do not match the clouds, too few points
 * after downsampling, invalid parameters) leaves hasConverged() false, the identity as the final
 * transformation, `output` untransformed, and a PCL_ERROR plus getResult().message explaining why.
 *
 * \tparam PointT point type of both clouds (needs x, y, z)
 * \tparam FeatureT descriptor type; only FPFHSignature33 can be computed internally
 * \author pcl_dgr developers
 * \ingroup registration
 */
template <typename PointT, typename FeatureT = pcl::FPFHSignature33>
class DGRRegistration : public Registration<PointT, PointT, float> {
public:
  using Base = Registration<PointT, PointT, float>;
  using typename Base::Matrix4;
  using typename Base::PointCloudSource;
  using typename Base::PointCloudSourceConstPtr;
  using typename Base::PointCloudTarget;
  using typename Base::PointCloudTargetConstPtr;

  using FeatureCloud = pcl::PointCloud<FeatureT>;
  using FeatureCloudConstPtr = typename FeatureCloud::ConstPtr;
  using WeightingPtr = std::shared_ptr<pcl_dgr::core::InlierWeighting>;

  using Ptr = shared_ptr<DGRRegistration<PointT, FeatureT>>;
  using ConstPtr = shared_ptr<const DGRRegistration<PointT, FeatureT>>;

  /** \brief Indoor preset (5 cm voxels) and the default weighting stage. */
  DGRRegistration();
  /** \brief Explicit parameters (see pcl_dgr::DGRParameters::indoor()/outdoor()). */
  explicit DGRRegistration(const pcl_dgr::DGRParameters& parameters);
  ~DGRRegistration() override = default;

  /** \brief Accepts empty clouds too (PCL's own setter silently keeps the previous cloud), so that
   * align() can report them. */
  void setInputSource(const PointCloudSourceConstPtr& cloud) override;
  void setInputTarget(const PointCloudTargetConstPtr& cloud) override;

  /** \brief Descriptors of the source cloud, one per input point. Reset with a null pointer. */
  void setSourceFeatures(const FeatureCloudConstPtr& features) { source_features_ = features; }
  FeatureCloudConstPtr getSourceFeatures() const { return source_features_; }
  /** \brief Descriptors of the target cloud, one per input point. Reset with a null pointer. */
  void setTargetFeatures(const FeatureCloudConstPtr& features) { target_features_ = features; }
  FeatureCloudConstPtr getTargetFeatures() const { return target_features_; }

  void setParameters(const pcl_dgr::DGRParameters& parameters) { parameters_ = parameters; }
  const pcl_dgr::DGRParameters& getParameters() const { return parameters_; }
  /** \brief Voxel size in metres; every radius of the pipeline scales with it. */
  void setVoxelSize(double voxel_size) { parameters_.voxel_size = voxel_size; }
  double getVoxelSize() const { return parameters_.voxel_size; }
  void setMutualFilter(bool mutual) { parameters_.mutual_filter = mutual; }
  /** \brief tau: weights below it are set to zero. */
  void setWeightThreshold(double tau) { parameters_.policy.weight_threshold = tau; }
  /** \brief tau_s: the safeguard runs when the clipped weights sum to less than max(min_sum, tau_s N). */
  void setSafeguardThreshold(double tau_s, double min_weight_sum = 200.0)
  {
    parameters_.policy.min_weight_fraction = tau_s;
    parameters_.policy.min_weight_sum = min_weight_sum;
  }
  void setUseSafeguard(bool use) { parameters_.use_safeguard = use; }
  void setSafeguardMethod(pcl_dgr::SafeguardMethod method) { parameters_.safeguard_method = method; }
  void setUseRefinement(bool use) { parameters_.use_refinement = use; }
  void setUseICP(bool use) { parameters_.use_icp = use; }
  void setSeed(std::uint64_t seed) { parameters_.seed = seed; }
  void setNumberOfThreads(int threads) { parameters_.num_threads = threads; }

  /** \brief The weighting stage. A null pointer means "none": every pair goes to the safeguard. */
  void setWeighting(const WeightingPtr& weighting) { weighting_ = weighting; }
  WeightingPtr getWeighting() const { return weighting_; }

  /** \brief What the last align() did. */
  const pcl_dgr::DGRResult& getResult() const { return result_; }
  pcl_dgr::core::RegistrationPath getPath() const { return result_.path; }
  /** \brief Source indices (into the input cloud) of the correspondences that agree with the
   * final pose within the RANSAC threshold, like SampleConsensusPrerejective::getInliers(). */
  const pcl::Indices& getInliers() const { return inliers_; }

protected:
  using Base::converged_;
  using Base::final_transformation_;
  using Base::input_;
  using Base::reg_name_;
  using Base::target_;
  using Base::transformation_;

  void computeTransformation(PointCloudSource& output, const Matrix4& guess) override;

  /** \brief Records a failure: identity, not converged, message and PCL_ERROR. */
  void fail(const std::string& message);
  /// The learned weighting's voxel size when the pose is to be found there and refined at the
  /// caller's finer voxel (DGRParameters::coarse_to_fine), else 0.
  double coarseVoxelSize() const;

  pcl_dgr::DGRParameters parameters_;
  FeatureCloudConstPtr source_features_;
  FeatureCloudConstPtr target_features_;
  WeightingPtr weighting_;
  pcl_dgr::DGRResult result_;
  pcl::Indices inliers_;

public:
  PCL_MAKE_ALIGNED_OPERATOR_NEW
};

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_dgr/registration/impl/dgr_registration.hpp>
#else
extern template class PCL_DGR_INSTANTIATION pcl::DGRRegistration<pcl::PointXYZ, pcl::FPFHSignature33>;
extern template class PCL_DGR_INSTANTIATION pcl::DGRRegistration<pcl::PointXYZI, pcl::FPFHSignature33>;
extern template class PCL_DGR_INSTANTIATION pcl::DGRRegistration<pcl::PointXYZRGB, pcl::FPFHSignature33>;
extern template class PCL_DGR_INSTANTIATION pcl::DGRRegistration<pcl::PointNormal, pcl::FPFHSignature33>;
#endif

PCL_DGR_API_END
