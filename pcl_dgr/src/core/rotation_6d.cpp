#include <pcl_dgr/core/rotation_6d.h>

#include <algorithm>

namespace pcl_dgr {
namespace core {

namespace {
constexpr double kFloor = 1e-8; // the reference's clamps on norms

struct GramSchmidt {
  Eigen::Vector3d a1, a2, x, u, y, z;
  double a1_norm, x_sq, u_norm, c;

  explicit GramSchmidt(const Vector6d& a) : a1(a.head<3>()), a2(a.tail<3>())
  {
    a1_norm = a1.norm();
    x = a1 / std::max(a1_norm, kFloor);
    x_sq = x.squaredNorm();
    c = x.dot(a2) / std::max(x_sq, kFloor);
    u = a2 - c * x;
    u_norm = u.norm();
    y = u / std::max(u_norm, kFloor);
    z = x.cross(y);
  }
};

// Gradient of v / max(|v|, floor) with respect to v, applied to the upstream gradient g.
Eigen::Vector3d normaliseBackward(const Eigen::Vector3d& normalised, double norm, const Eigen::Vector3d& g)
{
  if (norm > kFloor)
    return (g - normalised * normalised.dot(g)) / norm;
  return g / kFloor;
}
} // namespace

Vector6d rotationTo6D(const Eigen::Matrix3d& rotation)
{
  Vector6d a;
  a << rotation.col(0), rotation.col(1);
  return a;
}

Eigen::Matrix3d rotationFrom6D(const Vector6d& a)
{
  const GramSchmidt gs(a);
  Eigen::Matrix3d R;
  R << gs.x, gs.y, gs.z;
  return R;
}

Vector6d rotationFrom6DBackward(const Vector6d& a, const Eigen::Matrix3d& grad_rotation)
{
  const GramSchmidt gs(a);
  const Eigen::Vector3d gz = grad_rotation.col(2);
  // z = x cross y:  gz.(x cross y) = x.(y cross gz) = y.(gz cross x)
  Eigen::Vector3d gx = grad_rotation.col(0) + gs.y.cross(gz);
  const Eigen::Vector3d gy = grad_rotation.col(1) + gz.cross(gs.x);

  const Eigen::Vector3d gu = normaliseBackward(gs.y, gs.u_norm, gy);
  // u = a2 - c x,  c = (x.a2) / d,  d = max(|x|^2, floor)
  const double gu_x = gu.dot(gs.x);
  Eigen::Vector3d ga2 = gu;
  gx -= gs.c * gu;
  if (gs.x_sq > kFloor) {
    ga2 -= gu_x * gs.x / gs.x_sq;
    gx -= gu_x * (gs.a2 / gs.x_sq - 2.0 * gs.x.dot(gs.a2) * gs.x / (gs.x_sq * gs.x_sq));
  } else {
    ga2 -= gu_x * gs.x / kFloor;
    gx -= gu_x * gs.a2 / kFloor;
  }
  const Eigen::Vector3d ga1 = normaliseBackward(gs.x, gs.a1_norm, gx);

  Vector6d out;
  out << ga1, ga2;
  return out;
}

} // namespace core
} // namespace pcl_dgr
