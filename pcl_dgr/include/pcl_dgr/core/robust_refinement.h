#pragma once
/// @file Robust SE(3) refinement of a pose on weighted correspondences (DGR paper, Sec. 3.4).

#include <pcl_dgr/core/rigid_transform.h>

#include <Eigen/Core>

#include <string>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief How the robust energy is minimised.
enum class RefinementSolver {
  /// The reference: Adam on [6D rotation, translation], lr 0.1 decayed by 0.999 per iteration,
  /// at most 1000 iterations, stop after 20 cumulative iterations with relative change < 1e-4.
  Adam,
  /// Iteratively reweighted least squares on the same energy: each iteration solves a weighted
  /// Procrustes problem with weights w_i * rho'(s_i) in closed form (majorise-minimise).
  Irls
};

const char* toString(RefinementSolver solver);

/// @brief Options of the refinement. Defaults are the reference's (dgr-reference.md 1.9).
struct RefinementOptions {
  RefinementSolver solver = RefinementSolver::Adam;
  /// Residuals are measured in units of q, the reference's quantization size (2 x voxel size).
  double quantization_size = 0.10;
  int max_iterations = 1000;
  double learning_rate = 0.1;
  double learning_rate_decay = 0.999;
  double adam_beta1 = 0.9;
  double adam_beta2 = 0.999;
  double adam_epsilon = 1e-8;
  double break_threshold_ratio = 1e-4;
  int max_break_count = 20;
  double loss_floor = 1e-7;
  /// IRLS iteration limit and the relative loss change that ends it.
  int irls_max_iterations = 50;
  double irls_relative_tolerance = 1e-9;
};

/// @brief Outcome of a refinement.
struct RefinementResult {
  bool ok = false;     ///< false when the input was unusable; then transform = initial
  std::string message; ///< why it was not ok
  RigidTransform transform;
  int iterations = 0;
  double initial_loss = 0.0;
  double final_loss = 0.0;
};

/// @brief The reference's robust energy L = sum w_i l(s_i) / sum w_i with s_i = ||R x_i + t - y_i||^2 / q^2,
/// l(s) = s/2 for s < 1 and (sqrt(s + eps) - 1/2)/2 otherwise (eps = float32 epsilon). Note that
/// l is discontinuous at s = 1 (0.5 -> 0.25); this is the reference's loss, kept for faithfulness.
double robustRegistrationLoss(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                              const Eigen::VectorXd& weights, const RigidTransform& transform,
                              double quantization_size);

/// @brief Refines a pose on weighted correspondences. Only correspondences with w > 0 take part.
RefinementResult refineRigidTransform(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                      const Eigen::VectorXd& weights, const RigidTransform& initial,
                                      const RefinementOptions& options = {});

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
