#pragma once
/// @file Losses of the inlier network (reference 3.5) with their gradients in the logits.

#include <Eigen/Core>

#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace train {

/// @brief Binary cross-entropy on logits, averaged over the correspondences.
/// @param balanced average the positive and the negative class means instead (the reference's
/// use_balanced_loss option), so a 5 % inlier ratio does not drown the positives
/// @param grad receives dLoss/dlogit (same size as logits)
double binaryCrossEntropy(const std::vector<float>& logits, const std::vector<char>& labels, bool balanced,
                          std::vector<double>& grad);

/// @brief Rotation error in radians as a smooth function of R: 2 asin(||R - R*||_F / (2 sqrt 2)).
/// Equal to the geodesic angle, with a finite gradient everywhere except at R = R* exactly, where
/// the subgradient 0 is used. This avoids the reference's arccos clamp at 0.999, whose gradient
/// vanishes below 2.56 degrees (dgr-reference.md 3.5).
double rotationAngle(const Eigen::Matrix3d& R, const Eigen::Matrix3d& R_true, Eigen::Matrix3d* grad);

/// @brief The reference's Procrustes loss on w = sigmoid(logit) (w < 0.05 set to 0 with no
/// gradient): weighted Procrustes, then angle(R, R*) + translation_weight ||t - t*||.
struct ProcrustesLoss {
  bool valid = false; ///< false when the clipped weights sum to min_weight_sum or less (skipped,
                      ///< as the reference skips items with sum w <= 10) or the fit is degenerate
  double loss = 0.0;
  double rotation_error = 0.0;    ///< radians
  double translation_error = 0.0; ///< metres
};

/// @param grad receives dLoss/dlogit (zeros when the loss is not valid)
ProcrustesLoss procrustesLoss(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                              const std::vector<float>& logits, const Eigen::Matrix4d& ground_truth,
                              double weight_threshold, double min_weight_sum, double translation_weight,
                              std::vector<double>& grad);

} // namespace train
} // namespace pcl_dgr

PCL_DGR_API_END
