#pragma once
/// @file Plain rigid-transform value type shared by the core algorithms.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief A rigid motion y = R x + t (double precision, maps source to target).
struct RigidTransform {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  /// @brief The homogeneous 4x4 matrix with p_target = T * p_source.
  Eigen::Matrix4d matrix() const
  {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = rotation;
    T.topRightCorner<3, 1>() = translation;
    return T;
  }

  /// @brief Builds a transform from the top 3x4 block of a homogeneous matrix.
  static RigidTransform fromMatrix(const Eigen::Matrix4d& T)
  {
    RigidTransform out;
    out.rotation = T.topLeftCorner<3, 3>();
    out.translation = T.topRightCorner<3, 1>();
    return out;
  }

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return rotation * p + translation; }
};

/// @brief Rotation error in degrees, the benchmark's RE: the angle of R_a^T R_b.
double rotationErrorDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

/// @brief Translation error in metres, the benchmark's TE: ||t_a - t_b||.
double translationError(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

/// @brief Projects a nearly orthonormal matrix onto SO(3) (ground-truth files are only
/// approximately orthonormal, see the 3DMatch provenance notes).
Eigen::Matrix3d projectToRotation(const Eigen::Matrix3d& m);

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
