#pragma once
// Shared helpers of the synth tests: small, fast datasets and hand-made scenes.
#include <pcl_dgr/synth/synth.h>

#include <Eigen/Geometry>

namespace synth_test {

/// A dataset small enough for unit tests (and AddressSanitizer), built once per process.
inline pcl_dgr::synth::DatasetParams smallParams()
{
  pcl_dgr::synth::DatasetParams p;
  p.num_scenes = 2;
  p.fragments_per_scene = 6;
  p.frames_per_fragment = 6;
  p.num_pairs = 9;
  p.min_overlap = 0.2;
  p.max_overlap = 0.8;
  p.bin_width = 0.2;
  p.camera = pcl_dgr::synth::CameraIntrinsics::kinect(160, 120);
  p.fusion.voxel_size = 0.012;
  return p;
}

/// A closed box room with one box standing in front of the wall at y = 4, no clutter.
inline pcl_dgr::synth::Scene boxRoom(bool with_box = true)
{
  using namespace pcl_dgr::synth;
  Scene s;
  s.room_size = Eigen::Vector3d(4, 4, 3);
  auto quad = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
    Primitive p;
    p.shape = Shape::Quad;
    p.center = c;
    p.half_size = Eigen::Vector3d(u.norm(), v.norm(), 0);
    p.rotation.col(0) = u.normalized();
    p.rotation.col(1) = v.normalized();
    p.rotation.col(2) = u.normalized().cross(v.normalized());
    s.primitives.push_back(p);
  };
  const Eigen::Vector3d ex(1, 0, 0), ey(0, 1, 0), ez(0, 0, 1);
  quad(Eigen::Vector3d(2, 2, 0), ex * 2, ey * 2);
  quad(Eigen::Vector3d(2, 2, 3), ex * 2, ey * 2);
  quad(Eigen::Vector3d(2, 0, 1.5), ex * 2, ez * 1.5);
  quad(Eigen::Vector3d(2, 4, 1.5), ex * 2, ez * 1.5);
  quad(Eigen::Vector3d(0, 2, 1.5), ey * 2, ez * 1.5);
  quad(Eigen::Vector3d(4, 2, 1.5), ey * 2, ez * 1.5);
  if (with_box) {
    Primitive b;
    b.shape = Shape::Box;
    b.center = Eigen::Vector3d(2, 3.2, 1.3);
    b.half_size = Eigen::Vector3d(0.25, 0.2, 0.4);
    b.object_id = 0;
    s.primitives.push_back(b);
    s.num_objects = 1;
  }
  s.build();
  return s;
}

/// Camera at (2, y, 1.3) looking along +y (at the wall y = 4), no roll.
inline Eigen::Matrix4d frontalPose(double y)
{
  return pcl_dgr::synth::lookAt(Eigen::Vector3d(2, y, 1.3), Eigen::Vector3d(2, y + 1, 1.3));
}

} // namespace synth_test
