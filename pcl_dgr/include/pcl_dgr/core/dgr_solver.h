#pragma once
/// @file DGR's decision and pose estimation once every correspondence has a weight: clip the
/// weights, choose between the DGR path (weighted Procrustes + robust refinement) and the
/// safeguard, and report what happened. Knows nothing of PCL; pcl::DGRRegistration drives it.

#include <pcl_dgr/core/compatibility_consensus.h>
#include <pcl_dgr/core/correspondence_ransac.h>
#include <pcl_dgr/core/rigid_transform.h>
#include <pcl_dgr/core/robust_refinement.h>
#include <pcl_dgr/core/stage_timer.h>
#include <pcl_dgr/core/weighted_procrustes.h>

#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief Which estimator produced the pose.
enum class RegistrationPath {
  None,      ///< no pose (bad input, or every estimator failed)
  Dgr,       ///< weighted Procrustes on the network's weights, then robust refinement
  Safeguard, ///< sample consensus, because the weights said too few correspondences are valid
  Guess      ///< the caller's initial guess, which had more inliers than the estimated pose
};

const char* toString(RegistrationPath path);

/// @brief When the weights are trusted. Defaults are the reference's (dgr-reference.md 1.7):
/// phi(w) = w if w >= 0.05 else 0, and the DGR path iff sum phi(w) >= max(200, 0.05 N).
struct SafeguardPolicy {
  double weight_threshold = 0.05;    ///< tau: smaller weights are set to zero
  double min_weight_sum = 200.0;     ///< absolute floor on sum phi(w)
  double min_weight_fraction = 0.05; ///< tau_s: floor on sum phi(w) / N
};

/// @brief Result of a safeguard estimator, whatever implements it.
struct SafeguardOutcome {
  bool ok = false;
  RigidTransform transform;
  int num_inliers = 0;
  double fitness = 0.0; ///< inlier fraction of the correspondences
  int hypotheses = 0;   ///< hypotheses generated (RANSAC safeguards)
  std::string method;   ///< e.g. "guided_ransac", "correspondence_ransac", "prerejective"
  std::string message;
};

/// @brief Options of DgrSolver.
struct DgrSolverOptions {
  SafeguardPolicy policy;
  bool use_refinement = true;
  RefinementOptions refinement; ///< quantization_size is usually 2 x voxel size
  /// Weighted-consensus hypotheses tried besides the weighted Procrustes fit before refinement
  /// (0: the reference, Procrustes alone). The start of the refinement is whichever gathers the
  /// most weight within `consensus_threshold`; see weightedConsensus().
  int consensus_hypotheses = 100;
  double consensus_threshold = 0.10; ///< usually 2 x voxel size
  bool use_safeguard = true;         ///< false: "DGR without safeguard" (always the DGR path)
  /// Verification of the DGR pose (0: the reference, weights alone decide). When fewer than this
  /// fraction of all correspondences lie within the RANSAC threshold under the DGR pose, the
  /// safeguard runs too and the pose with more such inliers wins. Confident weights can be wrong
  /// at low overlap; an inlier count cannot be argued with.
  double verify_inlier_fraction = 0.05;
  RansacOptions ransac; ///< the default safeguard's settings
  /// The default safeguard draws its samples guided by the clipped weights and scores hypotheses by
  /// the weight they gather (RansacOptions::uniform_share, weight_score); false: uniform, the reference.
  bool guided_safeguard = true;
  int min_safeguard_inliers = 10; ///< fewer inliers than this: the safeguard failed
  /// The safeguard's pose is challenged by compatibilityConsensus() on the same correspondences
  /// (guided by the clipped weights when it is); the one with the higher truncatedScore() after
  /// refineOnInliers() wins. At a few percent inliers random samples miss the inliers' group, and
  /// a count of inliers favours a wrong pose's loose support. Off by default: measured, it adds
  /// little at 10-30 % overlap and costs two synthetic object pairs (benchmarks/README.md).
  bool compatibility_consensus = false;
  CompatibilityConsensusOptions compatibility; ///< inlier_threshold: usually the RANSAC threshold
};

/// @brief Everything DgrSolver decided and measured.
struct DgrSolution {
  RegistrationPath path = RegistrationPath::None;
  bool converged = false;
  RigidTransform transform;
  std::vector<float> weights; ///< phi(w): the weights after clipping (empty without weights)
  double weight_sum = 0.0;    ///< sum phi(w)
  int num_valid = 0;          ///< correspondences with phi(w) > 0
  bool weights_available = false;
  ProcrustesStatus procrustes_status = ProcrustesStatus::Ok;
  bool consensus_start = false; ///< refinement started from a consensus hypothesis, not Procrustes
  bool verified = false;        ///< the DGR pose was weakly supported and checked against the safeguard
  RefinementResult refinement;
  SafeguardOutcome safeguard;
  StageTimings timings;
  std::string message; ///< why the path was taken, or why it failed
};

/// @brief Signature of a safeguard estimator on the correspondences.
using SafeguardFunction =
    std::function<SafeguardOutcome(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target)>;

/// @brief The default safeguard: correspondence RANSAC (the reference's choice), guided by
/// `weights` when given.
SafeguardOutcome ransacSafeguard(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                 const RansacOptions& options, const std::vector<float>* weights = nullptr);

/// @brief Chooses and runs the DGR path or the safeguard for weighted correspondences.
/// @param weights raw weights in [0, 1] (one per column), or empty when no weighting stage ran
/// @param safeguard alternative safeguard; when empty, ransacSafeguard(options.ransac) is used
DgrSolution solveDgr(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const std::vector<float>& weights,
                     const DgrSolverOptions& options, const SafeguardFunction& safeguard = {});

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
