#pragma once
/// @file Calibration of the registration confidence: L2-regularised logistic regression by Newton's
/// method (IRLS) on standardised features, returned in the raw features' units.

#include <pcl_dgr/core/registration_confidence.h>

#include <array>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace train {

/// @brief A fitted logistic model: P(y = 1 | x) = sigmoid(intercept + coefficients . x).
struct LogisticFit {
  std::array<double, core::ConfidenceFeatures::kCount> coefficients{};
  double intercept = 0.0;
  double log_loss = 0.0; ///< mean negative log-likelihood on the data
  int iterations = 0;
};

/// @brief Fits y from x. Features are standardised before the fit, so `l2` (the penalty on the
/// standardised coefficients, not on the intercept) treats them alike; constant features get 0.
/// @throws std::invalid_argument on empty or mismatched input
LogisticFit fitLogistic(const std::vector<std::array<double, core::ConfidenceFeatures::kCount>>& x,
                        const std::vector<char>& y, double l2);

} // namespace train
} // namespace pcl_dgr

PCL_DGR_API_END
