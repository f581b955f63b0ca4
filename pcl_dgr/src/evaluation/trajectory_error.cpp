#include <pcl_dgr/evaluation/trajectory_error.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pcl_dgr {
namespace evaluation {

AbsoluteTrajectoryError absoluteTrajectoryError(const std::vector<Eigen::Matrix4d>& estimated,
                                                const std::vector<Eigen::Matrix4d>& truth, const std::vector<char>& use)
{
  if (estimated.size() != truth.size())
    throw std::invalid_argument("ATE: " + std::to_string(estimated.size()) + " estimated poses against " +
                                std::to_string(truth.size()) + " true ones");
  if (!use.empty() && use.size() != estimated.size())
    throw std::invalid_argument("ATE: the selection must have one flag per pose");
  std::vector<int> selected;
  for (std::size_t k = 0; k < estimated.size(); ++k)
    if (use.empty() || use[k])
      selected.push_back(static_cast<int>(k));
  if (selected.empty())
    throw std::invalid_argument("ATE: no poses to compare");
  Eigen::Matrix3Xd from(3, static_cast<Eigen::Index>(selected.size())), to(3, from.cols());
  for (std::size_t s = 0; s < selected.size(); ++s) {
    from.col(static_cast<Eigen::Index>(s)) = estimated[static_cast<std::size_t>(selected[s])].topRightCorner<3, 1>();
    to.col(static_cast<Eigen::Index>(s)) = truth[static_cast<std::size_t>(selected[s])].topRightCorner<3, 1>();
  }
  AbsoluteTrajectoryError ate;
  if (selected.size() >= 3)
    ate.alignment = Eigen::umeyama(from, to, false);
  else
    ate.alignment.topRightCorner<3, 1>() = to.rowwise().mean() - from.rowwise().mean();
  ate.per_pose.assign(estimated.size(), 0.0);
  double sum = 0, sum2 = 0;
  for (std::size_t s = 0; s < selected.size(); ++s) {
    const Eigen::Vector3d p = ate.alignment.topLeftCorner<3, 3>() * from.col(static_cast<Eigen::Index>(s)) +
                              ate.alignment.topRightCorner<3, 1>();
    const double e = (p - to.col(static_cast<Eigen::Index>(s))).norm();
    ate.per_pose[static_cast<std::size_t>(selected[s])] = e;
    sum += e;
    sum2 += e * e;
    ate.max = std::max(ate.max, e);
  }
  ate.mean = sum / static_cast<double>(selected.size());
  ate.rmse = std::sqrt(sum2 / static_cast<double>(selected.size()));
  return ate;
}

PoseError relativePoseError(const std::vector<Eigen::Matrix4d>& estimated, const std::vector<Eigen::Matrix4d>& truth,
                            int i, int j)
{
  const int n = static_cast<int>(estimated.size());
  if (estimated.size() != truth.size() || i < 0 || j < 0 || i >= n || j >= n)
    throw std::invalid_argument("relative pose error: pair (" + std::to_string(i) + ", " + std::to_string(j) +
                                ") is not in the trajectories");
  const auto& Ei = estimated[static_cast<std::size_t>(i)];
  const auto& Ej = estimated[static_cast<std::size_t>(j)];
  const auto& Ti = truth[static_cast<std::size_t>(i)];
  const auto& Tj = truth[static_cast<std::size_t>(j)];
  return poseError(Ei.inverse() * Ej, Ti.inverse() * Tj);
}

} // namespace evaluation
} // namespace pcl_dgr
