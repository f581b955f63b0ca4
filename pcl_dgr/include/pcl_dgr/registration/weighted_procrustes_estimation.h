#pragma once
/// @file pcl::registration::WeightedProcrustesEstimation: DGR's closed-form weighted rigid fit as a
/// PCL TransformationEstimation, usable wherever PCL takes one (ICP, SampleConsensusPrerejective, ...).

#include <pcl_dgr/core/weighted_procrustes.h>

#include <pcl/registration/transformation_estimation.h>

#include <atomic>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl {
namespace registration {

/** \brief Weighted rigid transformation estimation in closed form (Choy et al., CVPR 2020, Theorem 1).
 *
 * Solves min_{R,t} sum_i w_i ||R p_i + t - q_i||^2 in double precision with the reflection fix.
 *
 * Where the weights come from:
 *  - setWeights(): one weight per point pair, in the order the overload visits them (cloud order,
 *    index order, or correspondence order). Takes precedence.
 *  - setUseCorrespondenceWeights(true): read pcl::Correspondence::weight. Off by default because
 *    in PCL `weight` shares storage with `distance`: correspondences from CorrespondenceEstimation
 *    (e.g. inside ICP) carry squared distances there, which would silently weight by distance.
 *  - otherwise every pair has weight 1 (plain Kabsch/Umeyama without scale).
 *
 * Failure: for degenerate input (no positive weight, fewer than three positively weighted pairs,
 * collinear or coincident points, NaN, negative weights, size mismatch) the output is the identity,
 * a PCL_ERROR is printed and getLastStatus()/lastEstimationSucceeded() tell what happened. It never
 * returns a partial or NaN transform.
 *
 * \author pcl_dgr developers
 * \ingroup registration
 */
template <typename PointSource, typename PointTarget, typename Scalar = float>
class WeightedProcrustesEstimation : public TransformationEstimation<PointSource, PointTarget, Scalar> {
public:
  using Ptr = shared_ptr<WeightedProcrustesEstimation<PointSource, PointTarget, Scalar>>;
  using ConstPtr = shared_ptr<const WeightedProcrustesEstimation<PointSource, PointTarget, Scalar>>;
  using Matrix4 = typename TransformationEstimation<PointSource, PointTarget, Scalar>::Matrix4;

  WeightedProcrustesEstimation() = default;
  WeightedProcrustesEstimation(const WeightedProcrustesEstimation& other)
      : weights_(other.weights_), use_correspondence_weights_(other.use_correspondence_weights_),
        last_status_(other.last_status_.load())
  {}
  WeightedProcrustesEstimation& operator=(const WeightedProcrustesEstimation& other)
  {
    weights_ = other.weights_;
    use_correspondence_weights_ = other.use_correspondence_weights_;
    last_status_.store(other.last_status_.load());
    return *this;
  }
  ~WeightedProcrustesEstimation() override = default;

  void estimateRigidTransformation(const pcl::PointCloud<PointSource>& cloud_src,
                                   const pcl::PointCloud<PointTarget>& cloud_tgt,
                                   Matrix4& transformation_matrix) const override;

  void estimateRigidTransformation(const pcl::PointCloud<PointSource>& cloud_src, const pcl::Indices& indices_src,
                                   const pcl::PointCloud<PointTarget>& cloud_tgt,
                                   Matrix4& transformation_matrix) const override;

  void estimateRigidTransformation(const pcl::PointCloud<PointSource>& cloud_src, const pcl::Indices& indices_src,
                                   const pcl::PointCloud<PointTarget>& cloud_tgt, const pcl::Indices& indices_tgt,
                                   Matrix4& transformation_matrix) const override;

  void estimateRigidTransformation(const pcl::PointCloud<PointSource>& cloud_src,
                                   const pcl::PointCloud<PointTarget>& cloud_tgt,
                                   const pcl::Correspondences& correspondences,
                                   Matrix4& transformation_matrix) const override;

  /** \brief The DGR path: 3xN point matrices and N weights directly. */
  void estimateRigidTransformation(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                   const Eigen::VectorXd& weights, Matrix4& transformation_matrix) const;

  /** \brief Explicit weights, one per pair in the order of the next calls. */
  void setWeights(const std::vector<double>& weights) { weights_ = weights; }
  const std::vector<double>& getWeights() const { return weights_; }
  void clearWeights() { weights_.clear(); }

  /** \brief Read pcl::Correspondence::weight in the Correspondences overload (default false). */
  void setUseCorrespondenceWeights(bool use) { use_correspondence_weights_ = use; }
  bool getUseCorrespondenceWeights() const { return use_correspondence_weights_; }

  /** \brief Outcome of the last estimation (Ok, or why the identity was returned). An estimator
   * shared between threads records the status of whichever call finished last, without a race. */
  pcl_dgr::core::ProcrustesStatus getLastStatus() const { return last_status_.load(); }
  bool lastEstimationSucceeded() const { return getLastStatus() == pcl_dgr::core::ProcrustesStatus::Ok; }

protected:
  /** \brief Solves and writes T (identity on failure), recording the status. */
  void solve(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const Eigen::VectorXd& weights,
             Matrix4& transformation_matrix) const;
  /** \brief Explicit weights if set (checking their count), else ones. */
  bool weightsFor(std::size_t n, Eigen::VectorXd& w) const;

  std::vector<double> weights_;
  bool use_correspondence_weights_ = false;
  /// Written by const estimation calls, which PCL lets several threads make on one estimator.
  mutable std::atomic<pcl_dgr::core::ProcrustesStatus> last_status_{pcl_dgr::core::ProcrustesStatus::Ok};
};

} // namespace registration
} // namespace pcl

#include <pcl_dgr/registration/impl/weighted_procrustes_estimation.hpp>

PCL_DGR_API_END
