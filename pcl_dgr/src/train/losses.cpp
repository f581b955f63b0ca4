#include <pcl_dgr/train/losses.h>

#include <pcl_dgr/core/inlier_network.h>
#include <pcl_dgr/core/weighted_procrustes.h>

#include <algorithm>
#include <cmath>

namespace pcl_dgr {
namespace train {

namespace {
// log(1 + exp(x)) without overflow.
double softplus(double x) { return x > 0.0 ? x + std::log1p(std::exp(-x)) : std::log1p(std::exp(x)); }
} // namespace

double binaryCrossEntropy(const std::vector<float>& logits, const std::vector<char>& labels, bool balanced,
                          std::vector<double>& grad)
{
  const std::size_t n = logits.size();
  grad.assign(n, 0.0);
  if (n == 0)
    return 0.0;
  std::size_t positives = 0;
  for (char l : labels)
    positives += l ? 1 : 0;
  const std::size_t negatives = n - positives;
  double loss = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = logits[i];
    const double p = core::sigmoid(logits[i]);
    // BCE(x, y) = softplus(x) - y x;  d/dx = sigmoid(x) - y
    double scale = 1.0 / static_cast<double>(n);
    if (balanced)
      scale = labels[i] ? (positives ? 0.5 / positives : 0.0) : (negatives ? 0.5 / negatives : 0.0);
    loss += scale * (softplus(x) - (labels[i] ? x : 0.0));
    grad[i] = scale * (p - (labels[i] ? 1.0 : 0.0));
  }
  return loss;
}

double rotationAngle(const Eigen::Matrix3d& R, const Eigen::Matrix3d& R_true, Eigen::Matrix3d* grad)
{
  const Eigen::Matrix3d D = R - R_true;
  const double norm = D.norm();
  const double u = std::min(norm / (2.0 * std::sqrt(2.0)), 1.0 - 1e-9);
  const double angle = 2.0 * std::asin(u);
  if (grad) {
    grad->setZero();
    if (norm > 1e-12) {
      const double dangle_du = 2.0 / std::sqrt(1.0 - u * u);
      *grad = (dangle_du / (2.0 * std::sqrt(2.0) * norm)) * D;
    }
  }
  return angle;
}

ProcrustesLoss procrustesLoss(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                              const std::vector<float>& logits, const Eigen::Matrix4d& ground_truth,
                              double weight_threshold, double min_weight_sum, double translation_weight,
                              std::vector<double>& grad)
{
  const Eigen::Index n = source.cols();
  grad.assign(static_cast<std::size_t>(n), 0.0);
  ProcrustesLoss out;
  Eigen::VectorXd w(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double p = core::sigmoid(logits[static_cast<std::size_t>(i)]);
    w[i] = p < weight_threshold ? 0.0 : p;
  }
  if (w.sum() <= min_weight_sum)
    return out;
  const core::ProcrustesResult fit = core::weightedProcrustes(source, target, w);
  if (!fit.ok())
    return out;
  const Eigen::Matrix3d R_true = core::projectToRotation(ground_truth.topLeftCorner<3, 3>());
  const Eigen::Vector3d t_true = ground_truth.topRightCorner<3, 1>();
  Eigen::Matrix3d g_R;
  out.rotation_error = rotationAngle(fit.transform.rotation, R_true, &g_R);
  const Eigen::Vector3d dt = fit.transform.translation - t_true;
  out.translation_error = dt.norm();
  out.loss = out.rotation_error + translation_weight * out.translation_error;
  const Eigen::Vector3d g_t = out.translation_error > 1e-12
                                  ? Eigen::Vector3d(translation_weight * dt / out.translation_error)
                                  : Eigen::Vector3d::Zero();
  const Eigen::VectorXd g_w = core::weightedProcrustesBackward(source, target, w, fit, g_R, g_t);
  for (Eigen::Index i = 0; i < n; ++i)
    if (w[i] > 0.0) {
      const double p = w[i];
      grad[static_cast<std::size_t>(i)] = g_w[i] * p * (1.0 - p); // dsigmoid/dlogit
    }
  out.valid = std::isfinite(out.loss);
  if (!out.valid)
    std::fill(grad.begin(), grad.end(), 0.0);
  return out;
}

} // namespace train
} // namespace pcl_dgr
