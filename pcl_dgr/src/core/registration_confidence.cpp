#include <pcl_dgr/core/registration_confidence.h>

#include <pcl_dgr/core/radius_grid.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace pcl_dgr {
namespace core {

namespace {
/// The log of a constraint is taken from here up: below the degenerate threshold the model is not
/// consulted, and an exact zero must not become -inf.
constexpr double kSmallestConstraint = 1e-6;
} // namespace

std::array<double, ConfidenceFeatures::kCount> ConfidenceFeatures::values() const
{
  return {inlier_ratio,
          log_inliers,
          fitness,
          weighted_inlier_ratio,
          log_weight_sum,
          std::log(std::max(constraint, kSmallestConstraint)),
          inlier_rmse,
          safeguard_path,
          std::log(std::max(voxels_across, 1.0)),
          unweighted};
}

std::array<const char*, ConfidenceFeatures::kCount> ConfidenceFeatures::names()
{
  return {"inlier_ratio",   "log_inliers", "fitness",        "weighted_inlier_ratio", "log_weight_sum",
          "log_constraint", "inlier_rmse", "safeguard_path", "log_voxels_across",     "unweighted"};
}

double ConfidenceModel::predict(const ConfidenceFeatures& features) const
{
  if (features.constraint < degenerate_constraint)
    return 0.0;
  const auto x = features.values();
  double z = intercept;
  for (int k = 0; k < ConfidenceFeatures::kCount; ++k)
    z += coefficients[static_cast<std::size_t>(k)] * x[static_cast<std::size_t>(k)];
  if (!std::isfinite(z))
    return 0.0;
  return 1.0 / (1.0 + std::exp(-z));
}

std::string ConfidenceModel::toCode() const
{
  std::ostringstream s;
  s << std::setprecision(6) << "m.coefficients = {";
  for (int k = 0; k < ConfidenceFeatures::kCount; ++k)
    s << (k ? ", " : "") << coefficients[static_cast<std::size_t>(k)];
  s << "};\nm.intercept = " << intercept << ";\n";
  return s.str();
}

ConfidenceModel ConfidenceModel::defaultModel()
{
  // scripts/calibrate_confidence.sh with the shipped model, every pair at the voxel read off it:
  // 300 synthetic pairs of 30 rooms, 240 of 40 objects and 120 of 30 objects in clutter never
  // trained on, 60 and 40 pairs of two different rooms / objects, and the 25 real bunny pairs,
  // each unmoved and under one seeded motion (1570 problems, 874 right); log-loss 0.156. Order as
  // ConfidenceFeatures::names().
  ConfidenceModel m;
  m.coefficients = {10.2951, 2.76005, -1.57289, -1.32922, -0.716778, 1.64453, -23.7541, 0.949644, 0.0, 0.0};
  m.intercept = 5.51001;
  return m;
}

ConfidenceModel ConfidenceModel::outOfDomainModel()
{
  // scripts/calibrate_confidence.sh, second part: the same 1570 problems with the network off and
  // at automatic voxels of 12, 18 and 26 voxels across instead of 50, the 5847 poses without
  // weights or under 30 voxels across (3073 right), fitted by scripts/fit_confidence.py. Order as
  // ConfidenceFeatures::names().
  ConfidenceModel m;
  m.coefficients = {-9.3997, 2.18007, -1.02131, 0.434128, -0.246486, 2.10445, -27.643, 0.339468, -1.404, -1.01944};
  m.intercept = 14.2038;
  return m;
}

ConfidenceModel ConfidenceModel::outdoorModel()
{
  // pcl_dgr_benchmark --preset outdoor --methods dgr --rotations 1 --no-unrotated --fit-confidence
  // on synthetic streets never used elsewhere (seed 4242: 6 blocks, 200 HDL-64E pairs; seed 4243:
  // 3 blocks, 60 HDL-32E pairs; 10-30 m apart, each source moved before its features): 260 poses,
  // 185 right at 5 deg / 0.6 m, log-loss 0.11 (scripts/benchmark_outdoor.sh).
  ConfidenceModel m;
  m.coefficients = {86.9729, 3.6214, 10.2509, -4.18354, -0.105201, -1.14356, 27.7265, 0, 0, 0};
  m.intercept = -37.682;
  return m;
}

ConfidenceFeatures measureConfidenceFeatures(const Eigen::Matrix3Xd& source_voxels,
                                             const Eigen::Matrix3Xd& target_voxels,
                                             const std::vector<Eigen::Vector3f>& target_normals,
                                             const Eigen::Matrix3Xd& corr_source, const Eigen::Matrix3Xd& corr_target,
                                             const std::vector<float>& weights, const RigidTransform& pose,
                                             double threshold, bool safeguard_path, double voxels_across)
{
  ConfidenceFeatures f;
  f.safeguard_path = safeguard_path ? 1.0 : 0.0;
  f.voxels_across = voxels_across;
  const double thr2 = threshold * threshold;

  // Correspondences that agree with the pose.
  const Eigen::Index n = corr_source.cols();
  int inliers = 0;
  double weight_in = 0.0, weight_all = 0.0;
  const bool weighted = static_cast<Eigen::Index>(weights.size()) == n;
  for (Eigen::Index k = 0; k < n; ++k) {
    const bool in = (pose.apply(corr_source.col(k)) - corr_target.col(k)).squaredNorm() < thr2;
    inliers += in ? 1 : 0;
    if (weighted) {
      const double w = weights[static_cast<std::size_t>(k)];
      weight_all += w;
      weight_in += in ? w : 0.0;
    }
  }
  f.inlier_ratio = n > 0 ? static_cast<double>(inliers) / n : 0.0;
  f.log_inliers = std::log1p(static_cast<double>(inliers));
  f.weighted_inlier_ratio = weighted && weight_all > 0.0 ? weight_in / weight_all : f.inlier_ratio;
  f.log_weight_sum = weighted ? std::log1p(weight_all) : 0.0;
  f.unweighted = weighted ? 0.0 : 1.0;

  // The overlap: source voxels with a target voxel within the threshold.
  if (source_voxels.cols() == 0 || target_voxels.cols() == 0)
    return f;
  const RadiusGrid grid(target_voxels, threshold);
  std::vector<Eigen::Vector3d> moved;
  std::vector<int> partner;
  double sse = 0.0;
  for (Eigen::Index i = 0; i < source_voxels.cols(); ++i) {
    const Eigen::Vector3d p = pose.apply(source_voxels.col(i));
    double d2 = 0.0;
    const int j = grid.nearest(p, &d2);
    if (j < 0)
      continue;
    moved.push_back(p);
    partner.push_back(j);
    sse += d2;
  }
  f.fitness = static_cast<double>(moved.size()) / static_cast<double>(source_voxels.cols());
  f.inlier_rmse = moved.empty() ? 1.0 : std::sqrt(sse / static_cast<double>(moved.size())) / threshold;

  // How well the overlap pins the pose down: point-to-plane information with lever arms measured
  // from the overlap's centre in units of its radius, so the value has no unit and no frame.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  int used = 0;
  for (std::size_t k = 0; k < moved.size(); ++k)
    if (static_cast<std::size_t>(partner[k]) < target_normals.size() &&
        target_normals[static_cast<std::size_t>(partner[k])].allFinite()) {
      centre += moved[k];
      ++used;
    }
  if (used < 6)
    return f;
  centre /= used;
  double radius2 = 0.0;
  for (std::size_t k = 0; k < moved.size(); ++k)
    if (static_cast<std::size_t>(partner[k]) < target_normals.size() &&
        target_normals[static_cast<std::size_t>(partner[k])].allFinite())
      radius2 += (moved[k] - centre).squaredNorm();
  const double radius = std::sqrt(radius2 / used);
  if (!(radius > 0.0))
    return f;
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  for (std::size_t k = 0; k < moved.size(); ++k) {
    if (static_cast<std::size_t>(partner[k]) >= target_normals.size())
      continue;
    const Eigen::Vector3f& nf = target_normals[static_cast<std::size_t>(partner[k])];
    if (!nf.allFinite())
      continue;
    const Eigen::Vector3d nrm = nf.cast<double>().normalized();
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = ((moved[k] - centre) / radius).cross(nrm);
    J.tail<3>() = nrm;
    H.noalias() += J * J.transpose();
  }
  H /= used;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(H, Eigen::EigenvaluesOnly);
  f.constraint = std::max(0.0, eig.eigenvalues()[0]);
  return f;
}

} // namespace core
} // namespace pcl_dgr
