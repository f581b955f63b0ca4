#include <pcl_dgr/train/confidence_calibration.h>

#include <Eigen/Dense>

#include <cmath>
#include <stdexcept>

namespace pcl_dgr {
namespace train {

LogisticFit fitLogistic(const std::vector<std::array<double, core::ConfidenceFeatures::kCount>>& x,
                        const std::vector<char>& y, double l2)
{
  constexpr int K = core::ConfidenceFeatures::kCount;
  const Eigen::Index n = static_cast<Eigen::Index>(x.size());
  if (n == 0 || x.size() != y.size())
    throw std::invalid_argument("fitLogistic: empty or mismatched data");
  Eigen::MatrixXd X(n, K + 1);
  Eigen::VectorXd Y(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int k = 0; k < K; ++k)
      X(i, k) = x[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)];
    X(i, K) = 1.0;
    Y[i] = y[static_cast<std::size_t>(i)] ? 1.0 : 0.0;
  }
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(K), scale = Eigen::VectorXd::Ones(K);
  for (int k = 0; k < K; ++k) {
    mean[k] = X.col(k).mean();
    const double sd = std::sqrt((X.col(k).array() - mean[k]).square().mean());
    scale[k] = sd > 1e-12 ? sd : 0.0;
    for (Eigen::Index i = 0; i < n; ++i)
      X(i, k) = scale[k] > 0.0 ? (X(i, k) - mean[k]) / scale[k] : 0.0;
  }
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(K + 1);
  Eigen::VectorXd penalty = Eigen::VectorXd::Constant(K + 1, l2);
  penalty[K] = 0.0;
  LogisticFit fit;
  for (int it = 0; it < 100; ++it) {
    const Eigen::VectorXd z = X * beta;
    const Eigen::VectorXd p = (1.0 / (1.0 + (-z.array()).exp())).matrix();
    const Eigen::VectorXd w = (p.array() * (1.0 - p.array())).max(1e-9).matrix();
    const Eigen::VectorXd grad = X.transpose() * (p - Y) + penalty.cwiseProduct(beta);
    Eigen::MatrixXd H = X.transpose() * w.asDiagonal() * X;
    H.diagonal() += penalty + Eigen::VectorXd::Constant(K + 1, 1e-9);
    const Eigen::VectorXd step = H.ldlt().solve(grad);
    beta -= step;
    fit.iterations = it + 1;
    if (step.cwiseAbs().maxCoeff() < 1e-10)
      break;
  }
  // Back to raw units: beta_k (x_k - m_k) / s_k.
  double intercept = beta[K];
  for (int k = 0; k < K; ++k) {
    const double c = scale[k] > 0.0 ? beta[k] / scale[k] : 0.0;
    fit.coefficients[static_cast<std::size_t>(k)] = c;
    intercept -= c * mean[k];
  }
  fit.intercept = intercept;
  const Eigen::VectorXd z = X * beta;
  double loss = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    loss += std::log1p(std::exp(-std::abs(z[i]))) + std::max(z[i], 0.0) - Y[i] * z[i];
  fit.log_loss = loss / static_cast<double>(n);
  return fit;
}

} // namespace train
} // namespace pcl_dgr
