#include <pcl_dgr/core/weighted_procrustes.h>

#include <Eigen/SVD>

#include <cmath>

namespace pcl_dgr {
namespace core {

const char* toString(ProcrustesStatus status)
{
  switch (status) {
  case ProcrustesStatus::Ok: return "ok";
  case ProcrustesStatus::SizeMismatch: return "source, target and weights differ in size";
  case ProcrustesStatus::NonFinite: return "a point or weight is not finite";
  case ProcrustesStatus::NegativeWeight: return "a weight is negative";
  case ProcrustesStatus::TooFewPoints: return "fewer than 3 correspondences have a positive weight";
  case ProcrustesStatus::Degenerate: return "the weighted points are collinear or coincide";
  }
  return "unknown";
}

ProcrustesResult weightedProcrustes(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                    const Eigen::VectorXd& weights, const ProcrustesOptions& options)
{
  ProcrustesResult result;
  const Eigen::Index n = source.cols();
  if (target.cols() != n || weights.size() != n) {
    result.status = ProcrustesStatus::SizeMismatch;
    return result;
  }
  if (!source.allFinite() || !target.allFinite() || !weights.allFinite()) {
    result.status = ProcrustesStatus::NonFinite;
    return result;
  }
  if ((weights.array() < 0.0).any()) {
    result.status = ProcrustesStatus::NegativeWeight;
    return result;
  }
  result.num_positive = static_cast<int>((weights.array() > 0.0).count());
  if (result.num_positive < 3) {
    result.status = ProcrustesStatus::TooFewPoints;
    return result;
  }

  const double weight_sum = weights.sum(); // == sum |w| since w >= 0
  const double scale = 1.0 / (weight_sum + options.normalisation_epsilon);
  Eigen::Vector3d mu_x = (source * weights) * scale;
  Eigen::Vector3d mu_y = (target * weights) * scale;

  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double w = weights[i];
    if (w > 0.0)
      S.noalias() += (w * scale) * (target.col(i) - mu_y) * (source.col(i) - mu_x).transpose();
  }

  Eigen::JacobiSVD<Eigen::Matrix3d> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  result.singular_values = svd.singularValues();
  result.u = svd.matrixU();
  result.v = svd.matrixV();
  result.source_mean = mu_x;
  result.target_mean = mu_y;
  result.weight_sum = weight_sum;
  const double s1 = result.singular_values[0];
  if (!(s1 > 0.0) || result.singular_values[1] <= options.degeneracy_tolerance * s1) {
    result.status = ProcrustesStatus::Degenerate;
    return result;
  }
  if (result.u.determinant() * result.v.determinant() < 0.0)
    result.reflection[2] = -1.0;

  result.transform.rotation = result.u * result.reflection.asDiagonal() * result.v.transpose();
  result.transform.translation = mu_y - result.transform.rotation * mu_x;
  result.status = ProcrustesStatus::Ok;
  return result;
}

Eigen::VectorXd weightedProcrustesBackward(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                           const Eigen::VectorXd& weights, const ProcrustesResult& forward,
                                           const Eigen::Matrix3d& grad_rotation,
                                           const Eigen::Vector3d& grad_translation, const ProcrustesOptions& options)
{
  const Eigen::Index n = source.cols();
  Eigen::VectorXd grad_w = Eigen::VectorXd::Zero(n);
  if (!forward.ok())
    return grad_w;

  const Eigen::Matrix3d& R = forward.transform.rotation;
  const Eigen::Vector3d& mu_x = forward.source_mean;
  const Eigen::Vector3d& mu_y = forward.target_mean;

  // t = mu_y - R mu_x feeds back into R and both means.
  const Eigen::Matrix3d grad_R = grad_rotation - grad_translation * mu_x.transpose();
  const Eigen::Vector3d grad_mu_y = grad_translation;
  const Eigen::Vector3d grad_mu_x = -R.transpose() * grad_translation;

  // Derivative of the polar factor R = U' V^T of S = U' diag(lambda) V^T with U' = U D,
  // lambda = D sigma: dR = U' K V^T, K_ij = (M_ij - M_ji) / (lambda_i + lambda_j), M = U'^T dS V.
  const Eigen::Matrix3d u_prime = forward.u * forward.reflection.asDiagonal();
  const Eigen::Vector3d lambda = forward.reflection.cwiseProduct(forward.singular_values);
  const Eigen::Matrix3d A = u_prime.transpose() * grad_R * forward.v;
  Eigen::Matrix3d B = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      if (i == j)
        continue;
      const double denom = lambda[i] + lambda[j];
      if (std::abs(denom) > 1e-300)
        B(i, j) = (A(i, j) - A(j, i)) / denom;
    }
  const Eigen::Matrix3d grad_S = u_prime * B * forward.v.transpose();

  // dS/dw_hat_i = (y_i - mu_y)(x_i - mu_x)^T - (1 - c) (y_i mu_x^T + mu_y x_i^T), c = sum w_hat.
  const double denom = forward.weight_sum + options.normalisation_epsilon;
  const double one_minus_c = options.normalisation_epsilon / denom;
  const Eigen::Vector3d gS_mu_x = grad_S * mu_x;
  const Eigen::Vector3d gS_T_mu_y = grad_S.transpose() * mu_y;
  Eigen::VectorXd grad_w_hat(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d x = source.col(i);
    const Eigen::Vector3d y = target.col(i);
    grad_w_hat[i] = (y - mu_y).dot(grad_S * (x - mu_x)) - one_minus_c * (y.dot(gS_mu_x) + gS_T_mu_y.dot(x)) +
                    grad_mu_y.dot(y) + grad_mu_x.dot(x);
  }

  // w_hat_i = w_i / (sum_j w_j + eps); on the valid domain w >= 0, |w_j| = w_j.
  const double weighted = grad_w_hat.dot(weights);
  for (Eigen::Index k = 0; k < n; ++k)
    grad_w[k] = grad_w_hat[k] / denom - weighted / (denom * denom);
  return grad_w;
}

} // namespace core
} // namespace pcl_dgr
