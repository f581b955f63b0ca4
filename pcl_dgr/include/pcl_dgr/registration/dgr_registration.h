#pragma once
/// @file pcl::DGRRegistration: Deep Global Registration as a pcl::Registration.

#include <pcl_dgr/core/inlier_weighting.h>
#include <pcl_dgr/frontend/fcgf_signature.h>
#include <pcl_dgr/registration/dgr_parameters.h>
#include <pcl_dgr/registration/dgr_result.h>
#include <pcl_dgr/registration/register_pair.h>

#include <pcl/point_types.h>
#include <pcl/registration/registration.h>

#include <memory>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl {

/** \brief Deep Global Registration (Choy, Dong, Koltun, CVPR 2020): a global, correspondence-based
 * registration with the class shape of pcl::SampleConsensusPrerejective, so that code written for
 * it compiles and works with the class name swapped.
 *
 * align() runs:
 *  1. the working voxel: DGRParameters::voxel_size, or when it is 0 (the default constructor)
 *     one read off the clouds (frontend::chooseVoxelSize(): their point spacing and size, moved
 *     onto the network's 5 cm when within max_voxel_ratio of it);
 *  2. voxel downsampling of source (the points of setIndices() only) and target;
 *  3. descriptors: FPFH by default, or the ones given with setSourceFeatures()/setTargetFeatures()
 *     (one per input point; any PCL descriptor type);
 *  4. putative correspondences by exact nearest neighbour in descriptor space (optionally mutual;
 *     the safeguard draws from the k nearest, setCorrespondenceRandomness());
 *  5. a weight per correspondence from the weighting stage (setWeighting(): the learned 6D network
 *     pcl::registration::CorrespondenceRejectorConvNet6D, or none/uniform/oracle);
 *  6. phi(w) = w if w >= tau else 0; if the clipped weights sum to less than max(200, tau_s N) the
 *     safeguard (sample consensus) estimates the pose, else weighted Procrustes followed by robust
 *     refinement on SE(3);
 *  7. optionally point-to-point ICP on the downsampled clouds;
 *  8. a guess passed to align(output, guess) that is not the identity competes with that pose, as
 *     in SampleConsensusPrerejective: the one with more inliers is kept.
 *
 * hasConverged() is true only when the pose's own evidence says it is likely right: the
 * confidence reaches DGRParameters::confidence.min_confidence, at least min_support_inliers correspondences
 * agree with it, and at least the inlier fraction (setInlierFraction()) of the source points lies
 * within the inlier threshold of the target. getResult() says which path produced the pose, and
 * holds the weights, the correspondences, the time of every stage and the confidence. `output` is
 * transformed only when the pose converged (as SampleConsensusPrerejective does); the pose itself
 * is always available from getFinalTransformation() and getResult().
 *
 * Settings of the base classes (README "Coming from SampleConsensusPrerejective"):
 * | setter | effect |
 * |---|---|
 * | setMaximumIterations(n) | the safeguard's hypothesis cap (its confidence stop may end it earlier) |
 * | setMaxCorrespondenceDistance(d) | the inlier threshold: the safeguard's, getInliers()' and the inlier fraction's |
 * | setIndices() | only these source points are registered; getInliers() indexes the input cloud |
 * | setRANSACOutlierRejectionThreshold(), setRANSACIterations(), setTransformationEpsilon(), setTransformationRotationEpsilon(), setEuclideanFitnessEpsilon(), setSearchMethodSource() | no effect (none on SampleConsensusPrerejective either) |
 * | setSearchMethodTarget() | used by getFitnessScore() only |
 *
 * Bad input (empty or all-NaN clouds, feature counts that do not match the clouds, too few points
 * after downsampling, invalid parameters) leaves hasConverged() false, the identity as the final
 * transformation, `output` untransformed, and a PCL_ERROR plus getResult().message explaining why.
 *
 * \tparam PointSource point type of the source cloud (needs x, y, z)
 * \tparam PointTarget point type of the target cloud (needs x, y, z)
 * \tparam FeatureT descriptor type; only FPFHSignature33 can be computed internally
 * \author pcl_dgr developers
 * \ingroup registration
 */
template <typename PointSource, typename PointTarget = PointSource, typename FeatureT = pcl::FPFHSignature33>
class DGRRegistration : public Registration<PointSource, PointTarget, float> {
public:
  using Base = Registration<PointSource, PointTarget, float>;
  using typename Base::Matrix4;
  using typename Base::PointCloudSource;
  using typename Base::PointCloudSourceConstPtr;
  using typename Base::PointCloudTarget;
  using typename Base::PointCloudTargetConstPtr;

  using IndicesPtr = pcl::IndicesPtr;
  using IndicesConstPtr = pcl::IndicesConstPtr;
  using PointIndicesConstPtr = pcl::PointIndicesConstPtr;

  using FeatureCloud = pcl::PointCloud<FeatureT>;
  using FeatureCloudPtr = typename FeatureCloud::Ptr;
  using FeatureCloudConstPtr = typename FeatureCloud::ConstPtr;
  using WeightingPtr = std::shared_ptr<pcl_dgr::core::InlierWeighting>;

  using Ptr = shared_ptr<DGRRegistration<PointSource, PointTarget, FeatureT>>;
  using ConstPtr = shared_ptr<const DGRRegistration<PointSource, PointTarget, FeatureT>>;

  /** \brief The indoor settings with the voxel size read off the clouds at align()
   * (DGRParameters::automatic()), and the default weighting stage. */
  DGRRegistration();
  /** \brief Explicit parameters (see pcl_dgr::DGRParameters::indoor()/outdoor()/automatic()). */
  explicit DGRRegistration(const pcl_dgr::DGRParameters& parameters);
  ~DGRRegistration() override = default;

  /** \brief Accepts empty clouds too (PCL's own setter silently keeps the previous cloud), so that
   * align() can report them. */
  void setInputSource(const PointCloudSourceConstPtr& cloud) override;
  void setInputTarget(const PointCloudTargetConstPtr& cloud) override;

  /** \brief As PCL's: only these source points are registered. An index outside the source cloud
   * is reported by align() (hasConverged() false, the reason in getResult().message) instead of
   * being read by pcl::Registration::align(), which copies the indexed points before any check. */
  void setIndices(const IndicesPtr& indices) override;
  void setIndices(const IndicesConstPtr& indices) override;
  void setIndices(const PointIndicesConstPtr& indices) override;
  using Base::setIndices;

  /** \brief Descriptors of the source cloud, one per input point. Reset with a null pointer. */
  void setSourceFeatures(const FeatureCloudConstPtr& features) { source_features_ = features; }
  FeatureCloudConstPtr getSourceFeatures() const { return source_features_; }
  /** \brief Descriptors of the target cloud, one per input point. Reset with a null pointer. */
  void setTargetFeatures(const FeatureCloudConstPtr& features) { target_features_ = features; }
  FeatureCloudConstPtr getTargetFeatures() const { return target_features_; }

  /** \brief Points per safeguard hypothesis (3 to 16; SampleConsensusPrerejective's meaning). The
   * DGR path does not sample. */
  void setNumberOfSamples(int nr_samples)
  {
    parameters_.safeguard.ransac.sample_size = nr_samples;
    parameters_.safeguard.guided.sample_size = nr_samples;
  }
  int getNumberOfSamples() const { return parameters_.safeguardSampleSize(); }
  /** \brief The safeguard pairs each source point with one of its k nearest target descriptors
   * (drawn at random per hypothesis); k = 1: the nearest only. The network always weighs the
   * nearest: it was trained on nearest-neighbour correspondences. */
  void setCorrespondenceRandomness(int k) { parameters_.safeguard.correspondence_randomness = k; }
  int getCorrespondenceRandomness() const { return parameters_.safeguard.correspondence_randomness; }
  /** \brief Edge-length prerejection of the safeguard's samples, in [0, 1): every edge between two
   * sampled source points and the edge between their matches must be within this ratio. 0: off. */
  void setSimilarityThreshold(float similarity_threshold)
  {
    parameters_.safeguard.ransac.edge_length_similarity = similarity_threshold;
  }
  float getSimilarityThreshold() const
  {
    return static_cast<float>(parameters_.safeguard.ransac.edge_length_similarity);
  }
  /** \brief Required fraction, in [0, 1], of the source points (setIndices()' if given) that lie
   * within the inlier threshold of a target point under the pose, for hasConverged(). */
  void setInlierFraction(float inlier_fraction) { parameters_.confidence.inlier_fraction = inlier_fraction; }
  float getInlierFraction() const { return static_cast<float>(parameters_.confidence.inlier_fraction); }

  /** \brief Replaces every setting; the base classes' maximum iterations and correspondence
   * distance follow them. */
  void setParameters(const pcl_dgr::DGRParameters& parameters);
  /** \brief The settings align() uses, with those made through the base classes' setters. */
  pcl_dgr::DGRParameters getParameters() const;
  /** \brief Voxel size in metres (0: read off the clouds); every radius of the pipeline scales with it. */
  void setVoxelSize(double voxel_size) { parameters_.voxel_size = voxel_size; }
  double getVoxelSize() const { return parameters_.voxel_size; }
  void setMutualFilter(bool mutual) { parameters_.front_end.mutual_filter = mutual; }
  /** \brief tau: weights below it are set to zero. */
  void setWeightThreshold(double tau) { parameters_.weighting.policy.weight_threshold = tau; }
  /** \brief tau_s: the safeguard runs when the clipped weights sum to less than max(min_sum, tau_s N). */
  void setSafeguardThreshold(double tau_s, double min_weight_sum = 200.0)
  {
    parameters_.weighting.policy.min_weight_fraction = tau_s;
    parameters_.weighting.policy.min_weight_sum = min_weight_sum;
  }
  void setUseSafeguard(bool use) { parameters_.safeguard.enabled = use; }
  void setSafeguardMethod(pcl_dgr::SafeguardMethod method) { parameters_.safeguard.method = method; }
  void setUseRefinement(bool use) { parameters_.refinement.enabled = use; }
  void setUseICP(bool use) { parameters_.icp.enabled = use; }
  void setSeed(std::uint64_t seed) { parameters_.seed = seed; }
  void setNumberOfThreads(int threads) { parameters_.threads = threads; }

  /** \brief The weighting stage. A null pointer means "none": every pair goes to the safeguard. */
  void setWeighting(const WeightingPtr& weighting) { weighting_ = weighting; }
  WeightingPtr getWeighting() const { return weighting_; }

  /** \brief What the last align() did. */
  const pcl_dgr::DGRResult& getResult() const { return result_; }
  pcl_dgr::core::RegistrationPath getPath() const { return result_.path; }
  /** \brief As SampleConsensusPrerejective::getInliers(): indices into the source cloud of the
   * points (setIndices()' if given) whose nearest target point lies within the inlier threshold
   * under the final pose. */
  const pcl::Indices& getInliers() const;
  /** \brief The number of iterations the last align() ran (as NormalDistributionsTransform's): the
   * safeguard's hypotheses when it ran, else the robust refinement's iterations. */
  int getFinalNumIteration() const { return nr_iterations_; }

protected:
  using Base::converged_;
  using Base::corr_dist_threshold_;
  using Base::final_transformation_;
  using Base::indices_;
  using Base::input_;
  using Base::max_iterations_;
  using Base::nr_iterations_;
  using Base::reg_name_;
  using Base::target_;
  using Base::transformation_;

  void computeTransformation(PointCloudSource& output, const Matrix4& guess) override;

  /** \brief Records a failure: identity, not converged, message and PCL_ERROR. */
  void fail(const std::string& message);
  /// The automatic voxel when the pose is to be found there and refined at the finer working
  /// voxel (DGRParameters::front_end.coarse_to_fine), else 0.
  /** \brief SafeguardMethod::Prerejective: PCL's SampleConsensusPrerejective on the voxel points. */
  pcl_dgr::core::SafeguardOutcome prerejective(const pcl_dgr::PrerejectiveRequest& request) const;

  pcl_dgr::DGRParameters parameters_;
  FeatureCloudConstPtr source_features_;
  FeatureCloudConstPtr target_features_;
  WeightingPtr weighting_;
  pcl_dgr::DGRResult result_;

  /// What getInliers() counts against, kept from the last align(): counting every source point
  /// against the whole target is the dearest step on a raw 300k-point scan (a nearest-neighbour
  /// search per point), so it runs there only when align() needs it (inlier fraction, guess)
  /// and otherwise on the first getInliers().
  struct InlierQuery {
    PointCloudSourceConstPtr source;
    PointCloudTargetConstPtr target;
    pcl::Indices subset; ///< empty: every source point
    bool use_subset = false;
    Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
    double threshold = 0.0;
  };
  /// The inliers of each pose, on one grid over the target.
  std::vector<pcl::Indices> countInliers(const InlierQuery& query, const std::vector<Eigen::Matrix4d>& poses) const;
  /// Hands the base class the caller's indices that lie within the current source cloud, and
  /// remembers the first that does not.
  void applyIndices();
  IndicesPtr user_indices_;
  std::string bad_indices_;
  InlierQuery inlier_query_;
  mutable pcl::Indices inliers_;
  mutable bool inliers_ready_ = false;

public:
  PCL_MAKE_ALIGNED_OPERATOR_NEW
};

} // namespace pcl

#ifdef PCL_NO_PRECOMPILE
#include <pcl_dgr/registration/impl/dgr_registration.hpp>
#else
extern template class PCL_DGR_INSTANTIATION pcl::DGRRegistration<pcl::PointXYZ, pcl::PointXYZ, pcl::FPFHSignature33>;
extern template class PCL_DGR_INSTANTIATION pcl::DGRRegistration<pcl::PointXYZI, pcl::PointXYZI, pcl::FPFHSignature33>;
extern template class PCL_DGR_INSTANTIATION
    pcl::DGRRegistration<pcl::PointXYZRGB, pcl::PointXYZRGB, pcl::FPFHSignature33>;
extern template class PCL_DGR_INSTANTIATION
    pcl::DGRRegistration<pcl::PointNormal, pcl::PointNormal, pcl::FPFHSignature33>;
extern template class PCL_DGR_INSTANTIATION pcl::DGRRegistration<pcl::PointXYZ, pcl::PointXYZ, pcl::FCGFSignature32>;
extern template class PCL_DGR_INSTANTIATION
    pcl::DGRRegistration<pcl::PointNormal, pcl::PointNormal, pcl::FCGFSignature32>;
extern template class PCL_DGR_INSTANTIATION pcl::KdTreeFLANN<pcl::FCGFSignature32>;
#endif

PCL_DGR_API_END
