#include <pcl_dgr/core/rigid_transform.h>

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>

namespace pcl_dgr {
namespace core {

double rotationErrorDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b)
{
  const double c = std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

double translationError(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).norm(); }

Eigen::Matrix3d projectToRotation(const Eigen::Matrix3d& m)
{
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0)
    d(2, 2) = -1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

} // namespace core
} // namespace pcl_dgr
