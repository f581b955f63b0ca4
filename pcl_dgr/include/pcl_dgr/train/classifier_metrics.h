#pragma once
/// @file How well inlier probabilities separate inliers from outliers.

#include <cstddef>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace train {

/// @brief Confusion-matrix metrics at a threshold and the threshold-free ROC AUC.
struct ClassifierMetrics {
  std::size_t positives = 0, negatives = 0;
  std::size_t true_positives = 0, false_positives = 0;
  double precision = 0.0; ///< TP / (TP + FP) at the threshold
  double recall = 0.0;    ///< TP / positives at the threshold
  double auc = 0.5;       ///< area under the ROC curve (ties count half)
};

/// @brief Accumulates scores and labels over many pairs, then evaluates.
class ClassifierEvaluation {
public:
  void add(const std::vector<float>& scores, const std::vector<char>& labels);
  /// @param threshold a score >= threshold predicts "inlier"
  ClassifierMetrics evaluate(double threshold) const;
  std::size_t size() const { return scores_.size(); }

private:
  std::vector<float> scores_;
  std::vector<char> labels_;
};

} // namespace train
} // namespace pcl_dgr

PCL_DGR_API_END
