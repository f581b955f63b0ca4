#include <pcl_dgr/evaluation/pose_error.h>

#include <pcl_dgr/core/rigid_transform.h>

namespace pcl_dgr {
namespace evaluation {

PoseError poseError(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth)
{
  PoseError e;
  e.rotation_deg =
      core::rotationErrorDeg(estimate.topLeftCorner<3, 3>(), core::projectToRotation(truth.topLeftCorner<3, 3>()));
  e.translation = core::translationError(estimate.topRightCorner<3, 1>(), truth.topRightCorner<3, 1>());
  return e;
}

} // namespace evaluation
} // namespace pcl_dgr
