#include <pcl_dgr/core/robust_refinement.h>

#include <pcl_dgr/core/rotation_6d.h>
#include <pcl_dgr/core/weighted_procrustes.h>

#include <array>
#include <cmath>
#include <vector>

namespace pcl_dgr {
namespace core {

namespace {

constexpr double kFloat32Epsilon = 1.1920929e-7;
// Partial sums are formed over fixed blocks and added in block order, so the result does not
// depend on the number of threads.
constexpr Eigen::Index kBlock = 512;

double lossTerm(double s) { return s < 1.0 ? 0.5 * s : 0.5 * (std::sqrt(s + kFloat32Epsilon) - 0.5); }

// d l / d s
double lossSlope(double s) { return s < 1.0 ? 0.5 : 0.25 / std::sqrt(s + kFloat32Epsilon); }

struct ActiveSet {
  Eigen::Matrix3Xd source, target;
  Eigen::VectorXd weights;
  double weight_sum = 0.0;
};

ActiveSet activeCorrespondences(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                const Eigen::VectorXd& weights)
{
  ActiveSet set;
  const Eigen::Index n = (weights.array() > 0.0).count();
  set.source.resize(3, n);
  set.target.resize(3, n);
  set.weights.resize(n);
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < weights.size(); ++i)
    if (weights[i] > 0.0) {
      set.source.col(k) = source.col(i);
      set.target.col(k) = target.col(i);
      set.weights[k] = weights[i];
      ++k;
    }
  set.weight_sum = set.weights.sum();
  return set;
}

// Loss and its gradient in (R, t) over the active set.
struct LossAndGradient {
  double loss = 0.0;
  Eigen::Matrix3d grad_rotation = Eigen::Matrix3d::Zero();
  Eigen::Vector3d grad_translation = Eigen::Vector3d::Zero();
};

LossAndGradient evaluate(const ActiveSet& set, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double q,
                         bool with_gradient)
{
  const Eigen::Index n = set.weights.size();
  const Eigen::Index blocks = (n + kBlock - 1) / kBlock;
  std::vector<std::array<double, 13>> partial(static_cast<size_t>(blocks));
  const double inv_q2 = 1.0 / (q * q);
#pragma omp parallel for schedule(static) if (n > 4 * kBlock)
  for (Eigen::Index b = 0; b < blocks; ++b) {
    std::array<double, 13> acc{};
    const Eigen::Index end = std::min(n, (b + 1) * kBlock);
    for (Eigen::Index i = b * kBlock; i < end; ++i) {
      const Eigen::Vector3d x = set.source.col(i);
      const Eigen::Vector3d e = R * x + t - set.target.col(i);
      const double s = e.squaredNorm() * inv_q2;
      const double w = set.weights[i];
      acc[0] += w * lossTerm(s);
      if (with_gradient) {
        // dl/de = dl/ds * 2 e / q^2
        const Eigen::Vector3d g = (w * lossSlope(s) * 2.0 * inv_q2) * e;
        acc[1] += g[0];
        acc[2] += g[1];
        acc[3] += g[2];
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c)
            acc[4 + 3 * r + c] += g[r] * x[c];
      }
    }
    partial[static_cast<size_t>(b)] = acc;
  }
  LossAndGradient out;
  std::array<double, 13> total{};
  for (const auto& p : partial)
    for (int k = 0; k < 13; ++k)
      total[k] += p[k];
  const double inv_w = 1.0 / set.weight_sum;
  out.loss = total[0] * inv_w;
  out.grad_translation << total[1], total[2], total[3];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      out.grad_rotation(r, c) = total[4 + 3 * r + c];
  out.grad_translation *= inv_w;
  out.grad_rotation *= inv_w;
  return out;
}

RefinementResult refineAdam(const ActiveSet& set, const RigidTransform& initial, const RefinementOptions& o)
{
  using Vector9d = Eigen::Matrix<double, 9, 1>;
  Vector9d params;
  params << rotationTo6D(initial.rotation), initial.translation;
  Vector9d m = Vector9d::Zero(), v = Vector9d::Zero();

  auto rotationOf = [](const Vector9d& p) { return rotationFrom6D(p.head<6>()); };

  RefinementResult result;
  result.ok = true;
  double loss_prev = evaluate(set, rotationOf(params), params.tail<3>(), o.quantization_size, false).loss;
  result.initial_loss = loss_prev;
  int break_counter = 0;
  double lr = o.learning_rate;
  double beta1_power = 1.0, beta2_power = 1.0;
  int it = 0;
  for (; it < o.max_iterations; ++it) {
    const Vector6d rot6d = params.head<6>();
    const LossAndGradient lg = evaluate(set, rotationFrom6D(rot6d), params.tail<3>(), o.quantization_size, true);
    if (lg.loss < o.loss_floor)
      break;
    Vector9d grad;
    grad << rotationFrom6DBackward(rot6d, lg.grad_rotation), lg.grad_translation;

    beta1_power *= o.adam_beta1;
    beta2_power *= o.adam_beta2;
    m = o.adam_beta1 * m + (1.0 - o.adam_beta1) * grad;
    v = o.adam_beta2 * v + (1.0 - o.adam_beta2) * grad.cwiseAbs2();
    const Vector9d m_hat = m / (1.0 - beta1_power);
    const Vector9d v_hat = v / (1.0 - beta2_power);
    params -= lr * (m_hat.array() / (v_hat.array().sqrt() + o.adam_epsilon)).matrix();
    lr *= o.learning_rate_decay; // ExponentialLR stepped after every optimiser step

    // The reference counts small relative changes cumulatively (never reset) and compares the
    // pre-step loss with the previous pre-step loss; at the first iteration the change is 0.
    if (std::abs(loss_prev - lg.loss) < loss_prev * o.break_threshold_ratio) {
      if (++break_counter >= o.max_break_count) {
        ++it;
        break;
      }
    }
    loss_prev = lg.loss;
  }
  result.iterations = it;
  result.transform.rotation = rotationOf(params);
  result.transform.translation = params.tail<3>();
  result.final_loss =
      evaluate(set, result.transform.rotation, result.transform.translation, o.quantization_size, false).loss;
  return result;
}

RefinementResult refineIrls(const ActiveSet& set, const RigidTransform& initial, const RefinementOptions& o)
{
  RefinementResult result;
  result.ok = true;
  RigidTransform current = initial;
  double loss = evaluate(set, current.rotation, current.translation, o.quantization_size, false).loss;
  result.initial_loss = loss;
  RigidTransform best = current;
  double best_loss = loss;
  const Eigen::Index n = set.weights.size();
  const double inv_q2 = 1.0 / (o.quantization_size * o.quantization_size);
  Eigen::VectorXd irls_weights(n);
  int it = 0;
  for (; it < o.irls_max_iterations; ++it) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const double s = (current.apply(set.source.col(i)) - set.target.col(i)).squaredNorm() * inv_q2;
      irls_weights[i] = set.weights[i] * lossSlope(s);
    }
    const ProcrustesResult step = weightedProcrustes(set.source, set.target, irls_weights);
    if (!step.ok())
      break;
    current = step.transform;
    const double new_loss = evaluate(set, current.rotation, current.translation, o.quantization_size, false).loss;
    const bool improved = new_loss < best_loss;
    if (improved) {
      best = current;
      best_loss = new_loss;
    }
    const double change = std::abs(loss - new_loss);
    loss = new_loss;
    if (change <= o.irls_relative_tolerance * std::max(loss, 1e-300) || loss < o.loss_floor) {
      ++it;
      break;
    }
  }
  result.iterations = it;
  result.transform = best;
  result.final_loss = best_loss;
  return result;
}

} // namespace

const char* toString(RefinementSolver solver)
{
  switch (solver) {
  case RefinementSolver::Adam: return "adam";
  case RefinementSolver::Irls: return "irls";
  }
  return "unknown";
}

double robustRegistrationLoss(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                              const Eigen::VectorXd& weights, const RigidTransform& transform, double quantization_size)
{
  const ActiveSet set = activeCorrespondences(source, target, weights);
  if (set.weights.size() == 0)
    return 0.0;
  return evaluate(set, transform.rotation, transform.translation, quantization_size, false).loss;
}

RefinementResult refineRigidTransform(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                      const Eigen::VectorXd& weights, const RigidTransform& initial,
                                      const RefinementOptions& options)
{
  RefinementResult failed;
  failed.transform = initial;
  if (source.cols() != target.cols() || source.cols() != weights.size()) {
    failed.message = "source, target and weights differ in size";
    return failed;
  }
  if (!source.allFinite() || !target.allFinite() || !weights.allFinite() || !initial.rotation.allFinite() ||
      !initial.translation.allFinite()) {
    failed.message = "non-finite input";
    return failed;
  }
  if (!(options.quantization_size > 0.0)) {
    failed.message = "quantization size must be positive";
    return failed;
  }
  const ActiveSet set = activeCorrespondences(source, target, weights);
  if (set.weights.size() < 3) {
    failed.message = "fewer than 3 correspondences with positive weight";
    return failed;
  }
  RefinementResult result =
      options.solver == RefinementSolver::Adam ? refineAdam(set, initial, options) : refineIrls(set, initial, options);
  if (!result.transform.rotation.allFinite() || !result.transform.translation.allFinite()) {
    failed.message = "refinement diverged";
    return failed;
  }
  return result;
}

} // namespace core
} // namespace pcl_dgr
