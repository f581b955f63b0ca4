#include <pcl_dgr/train/classifier_metrics.h>

#include <algorithm>
#include <numeric>

namespace pcl_dgr {
namespace train {

void ClassifierEvaluation::add(const std::vector<float>& scores, const std::vector<char>& labels)
{
  scores_.insert(scores_.end(), scores.begin(), scores.end());
  labels_.insert(labels_.end(), labels.begin(), labels.begin() + static_cast<long>(scores.size()));
}

ClassifierMetrics ClassifierEvaluation::evaluate(double threshold) const
{
  ClassifierMetrics m;
  const std::size_t n = scores_.size();
  for (std::size_t i = 0; i < n; ++i) {
    const bool positive = labels_[i] != 0;
    (positive ? m.positives : m.negatives)++;
    if (scores_[i] >= threshold)
      (positive ? m.true_positives : m.false_positives)++;
  }
  m.precision = m.true_positives + m.false_positives
                    ? static_cast<double>(m.true_positives) / static_cast<double>(m.true_positives + m.false_positives)
                    : 0.0;
  m.recall = m.positives ? static_cast<double>(m.true_positives) / static_cast<double>(m.positives) : 0.0;
  if (m.positives == 0 || m.negatives == 0)
    return m;
  // Mann-Whitney U: AUC = (sum of positive ranks - P(P+1)/2) / (P N), with average ranks for ties.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return scores_[a] < scores_[b]; });
  double rank_sum = 0.0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j + 1 < n && scores_[order[j + 1]] == scores_[order[i]])
      ++j;
    const double rank = 0.5 * static_cast<double>(i + j) + 1.0;
    for (std::size_t k = i; k <= j; ++k)
      if (labels_[order[k]])
        rank_sum += rank;
    i = j + 1;
  }
  const double P = static_cast<double>(m.positives), N = static_cast<double>(m.negatives);
  m.auc = (rank_sum - P * (P + 1.0) / 2.0) / (P * N);
  return m;
}

} // namespace train
} // namespace pcl_dgr
