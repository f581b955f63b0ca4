#pragma once
/// @file Surface normals of a voxelised cloud by principal component analysis of each point's
/// neighbourhood, and their orientation toward a viewpoint. PCL-free.

#include <pcl_dgr/frontend/radius_neighbourhoods.h>

#include <Eigen/Core>

#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief Unit normal of every point: the direction of least variance of its inner neighbourhood
/// (RadiusNeighbourhoods::innerSize, which includes the point), computed in double precision.
/// Points with fewer than 3 neighbours get NaN. The sign is a deterministic function of the local
/// geometry only (the component of largest magnitude is made positive), so it carries no meaning:
/// orient the normals, or use sign-invariant features.
std::vector<Eigen::Vector3f> estimateNormals(const std::vector<Eigen::Vector3f>& points,
                                             const RadiusNeighbourhoods& neighbourhoods);

/// @brief Flips every normal toward `viewpoint` (PCL's flipNormalTowardsViewpoint convention:
/// n . (viewpoint - p) >= 0 afterwards). NaN normals stay NaN.
void orientTowardViewpoint(const std::vector<Eigen::Vector3f>& points, std::vector<Eigen::Vector3f>& normals,
                           const Eigen::Vector3f& viewpoint);

} // namespace frontend
} // namespace pcl_dgr

PCL_DGR_API_END
