#pragma once
/// @file The continuous 6D rotation representation (Zhou et al. 2019) used by DGR's refinement.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// @brief The 6D representation of a rotation: its first two columns stacked [R(:,0); R(:,1)].
Vector6d rotationTo6D(const Eigen::Matrix3d& rotation);

/// @brief Gram-Schmidt map from 6D to SO(3), exactly as the reference's ortho2rotation:
/// x = a1/max(|a1|,1e-8), u = a2 - (x.a2)/max(|x|^2,1e-8) x, y = u/max(|u|,1e-8), z = x cross y,
/// R = [x y z] (columns).
Eigen::Matrix3d rotationFrom6D(const Vector6d& a);

/// @brief Back-propagates dL/dR through rotationFrom6D() to dL/da.
Vector6d rotationFrom6DBackward(const Vector6d& a, const Eigen::Matrix3d& grad_rotation);

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
