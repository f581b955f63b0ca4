// Fusion of frames into fragments, and the spatial hash / overlap ratio.
#include "synth_test_util.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

using namespace pcl_dgr::synth;

namespace {

double percentile(std::vector<double> v, double q)
{
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))];
}

} // namespace

TEST_CASE("TSDF fusion of a plane gives grid points in a thin band around it", "[synth][fusion]")
{
  const Scene room = synth_test::boxRoom(false);
  const CameraIntrinsics cam = CameraIntrinsics::kinect(160, 120);
  SensorParams ideal;
  ideal.enable_noise = false;
  ideal.enable_dropout = false;
  std::vector<DepthFrame> frames;
  std::vector<Eigen::Matrix4d> to_ref;
  const Eigen::Matrix4d ref = synth_test::frontalPose(2.0);
  for (int k = 0; k < 3; ++k) {
    const Eigen::Matrix4d pose = synth_test::frontalPose(2.0 - 0.05 * k);
    frames.push_back(renderDepth(room, pose, cam, ideal, k));
    to_ref.push_back(ref.inverse() * pose);
  }
  FusionParams fp;
  fp.voxel_size = 0.01;
  const std::vector<Eigen::Vector3f> pts = fuseFrames(frames, to_ref, cam, fp);
  REQUIRE(pts.size() > 1000);
  std::size_t on_wall = 0;
  for (const Eigen::Vector3f& p : pts) {
    for (int a = 0; a < 3; ++a) {
      const double g = p[a] / fp.voxel_size;
      REQUIRE(std::abs(g - std::round(g)) < 1e-3);
    }
    // The far wall is at z = 2 in the reference camera frame; the band is |sdf| < 0.2 * 5 voxels.
    if (std::abs(p.x()) < 0.5 && std::abs(p.y()) < 0.4) {
      ++on_wall;
      CHECK(std::abs(p.z() - 2.0) <= fp.voxel_size + 1e-6);
    }
  }
  CHECK(on_wall > 500);
  // Voxel averaging of noise-free frames puts points exactly on the surface.
  fp.method = FusionMethod::VoxelAverage;
  for (const Eigen::Vector3f& p : fuseFrames(frames, to_ref, cam, fp))
    if (std::abs(p.x()) < 0.5 && std::abs(p.y()) < 0.4)
      REQUIRE(std::abs(p.z() - 2.0) < 1e-4);
  // Bad input is rejected.
  to_ref.pop_back();
  CHECK_THROWS_AS(fuseFrames(frames, to_ref, cam, fp), std::invalid_argument);
}

TEST_CASE("Fused noisy fragments lie on the true surfaces within the noise", "[synth][fusion]")
{
  const Scene scene = SceneGenerator(SceneParams(), 21).makeScene(0);
  DatasetParams p = synth_test::smallParams();
  p.fragments_per_scene = 2;
  const auto clips = planClips(scene, p, 21);
  const Fragment f = scanFragment(scene, 0, clips[0], p, 21);
  REQUIRE(f.points.size() > 5000);
  REQUIRE(f.pose.isApprox(clips[0][0]));
  std::vector<double> d;
  for (std::size_t i = 0; i < f.points.size(); i += 7) {
    const Eigen::Vector3d w = (f.pose * f.points[i].cast<double>().homogeneous()).head<3>();
    d.push_back(scene.surfaceDistance(w));
  }
  const double p50 = percentile(d, 0.5), p90 = percentile(d, 0.9);
  INFO("distance to the true surfaces: median " << p50 << " p90 " << p90);
  // TSDF band (+-0.2 * 6 cm at 12 mm voxels) plus grid snapping plus fused noise and drift.
  CHECK(p50 < 0.008);
  CHECK(p90 < 0.02);
}

TEST_CASE("PointGrid queries agree with brute force; overlap ratio is correct", "[synth][overlap]")
{
  Rng rng(1);
  std::vector<Eigen::Vector3f> a, b;
  for (int i = 0; i < 3000; ++i)
    a.emplace_back(static_cast<float>(rng.uniform(-0.5, 0.5)), static_cast<float>(rng.uniform(-0.5, 0.5)),
                   static_cast<float>(rng.uniform(-0.1, 0.1)));
  for (int i = 0; i < 500; ++i)
    b.emplace_back(static_cast<float>(rng.uniform(-0.6, 0.6)), static_cast<float>(rng.uniform(-0.6, 0.6)),
                   static_cast<float>(rng.uniform(-0.2, 0.2)));
  const PointGrid grid(a, 0.05);
  for (const Eigen::Vector3f& q : b) {
    float best = 1e9f;
    for (const Eigen::Vector3f& p : a)
      best = std::min(best, (p - q).norm());
    const float nd = grid.nearestDistance(q, 0.05f);
    if (best <= 0.05f) {
      REQUIRE(nd == Approx(best).margin(1e-6));
      REQUIRE(grid.hasNeighbour(q, 0.05f));
    } else {
      REQUIRE(std::isinf(nd));
      REQUIRE_FALSE(grid.hasNeighbour(q, 0.05f));
    }
    REQUIRE(grid.hasNeighbour(q, 0.02f) == (best <= 0.02f));
  }
  const Eigen::Matrix4d I = Eigen::Matrix4d::Identity();
  CHECK(computeOverlap(a, a, I, 0.025) == 1.0);
  // A plane sampled on a 1 cm grid and moved 60 % of its width sideways overlaps by 40 %.
  std::vector<Eigen::Vector3f> plane;
  for (int x = 0; x < 100; ++x)
    for (int y = 0; y < 50; ++y)
      plane.emplace_back(0.01f * x, 0.01f * y, 0.0f);
  Eigen::Matrix4d T = I;
  T(0, 3) = 0.6;
  CHECK(computeOverlap(plane, plane, T, 0.005) == Approx(0.4).margin(1e-9));
  CHECK(computeOverlap(plane, grid, I, 0.05, 1) >= 0.0);
  CHECK_THROWS_AS(computeOverlap(plane, grid, I, 0.06, 1), std::invalid_argument);
}
