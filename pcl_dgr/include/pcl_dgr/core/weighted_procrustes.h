#pragma once
/// @file Closed-form weighted Procrustes (DGR paper, Theorem 1) with its gradient in the weights.

#include <pcl_dgr/core/rigid_transform.h>

#include <Eigen/Core>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief Why a weighted Procrustes problem could or could not be solved.
enum class ProcrustesStatus {
  Ok,             ///< A unique rigid transform was found.
  SizeMismatch,   ///< Source, target and weights differ in length.
  NonFinite,      ///< A point or a weight is NaN or infinite.
  NegativeWeight, ///< A weight is negative; weights must be >= 0.
  TooFewPoints,   ///< Fewer than three correspondences carry a positive weight.
  Degenerate      ///< The weighted points are collinear (or coincide): the rotation is not unique.
};

/// @brief Human-readable name of a status, for error messages.
const char* toString(ProcrustesStatus status);

/// @brief Options of the weighted Procrustes solver.
struct ProcrustesOptions {
  /// Added to the weight sum before normalising, as the reference does (float32 machine epsilon),
  /// so the normalised weights sum to W/(W+eps) rather than exactly one.
  double normalisation_epsilon = 1.1920929e-7;
  /// The problem is Degenerate when sigma_2(S) <= tolerance * sigma_1(S) for the 3x3 weighted
  /// cross-covariance S: with rank(S) < 2 the rotation about the remaining axis is free.
  double degeneracy_tolerance = 1e-9;
};

/// @brief Solution of a weighted Procrustes problem, with what the backward pass needs.
struct ProcrustesResult {
  ProcrustesStatus status = ProcrustesStatus::SizeMismatch;
  /// The transform (identity unless status is Ok).
  RigidTransform transform;
  /// Number of correspondences with a positive weight.
  int num_positive = 0;
  /// Singular values of the weighted cross-covariance, descending.
  Eigen::Vector3d singular_values = Eigen::Vector3d::Zero();

  // Intermediate quantities of the forward pass, kept for weightedProcrustesBackward().
  Eigen::Matrix3d u = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d v = Eigen::Matrix3d::Identity();
  Eigen::Vector3d reflection = Eigen::Vector3d::Ones(); ///< diagonal of D in R = U D V^T
  Eigen::Vector3d source_mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_mean = Eigen::Vector3d::Zero();
  double weight_sum = 0.0;

  bool ok() const { return status == ProcrustesStatus::Ok; }
};

/// @brief Solves min_{R,t} sum_i w_i ||R x_i + t - y_i||^2 in closed form.
///
/// Follows the reference exactly: normalised weights w_i / (sum|w| + eps), weighted means, the
/// cross-covariance S = sum w_i (y_i - mu_y)(x_i - mu_x)^T decomposed by SVD in double precision,
/// and the reflection fix D = diag(1, 1, sign(det(U) det(V))). Never throws: invalid input yields
/// a non-Ok status and the identity transform.
/// @param source 3 x N source points x_i
/// @param target 3 x N target points y_i (column i corresponds to source column i)
/// @param weights N weights, >= 0
ProcrustesResult weightedProcrustes(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                    const Eigen::VectorXd& weights, const ProcrustesOptions& options = {});

/// @brief Gradient of a scalar loss L(R, t) with respect to the weights, through the closed form.
///
/// Uses the derivative of the polar factor of S (R = U D V^T) and of the weighted means. Requires
/// a forward result with status Ok. Weights live on w >= 0, so at w_j = 0 this is the one-sided
/// (right) derivative; callers that clip weights to zero mask those entries themselves.
/// @param grad_rotation dL/dR (3x3)
/// @param grad_translation dL/dt
/// @return dL/dw (N)
Eigen::VectorXd weightedProcrustesBackward(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                           const Eigen::VectorXd& weights, const ProcrustesResult& forward,
                                           const Eigen::Matrix3d& grad_rotation,
                                           const Eigen::Vector3d& grad_translation,
                                           const ProcrustesOptions& options = {});

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
