// The virtual depth sensor: noise statistics, quantisation, missing data, determinism.
#include "synth_test_util.h"

#include <catch2/catch.hpp>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <cmath>

using namespace pcl_dgr::synth;

TEST_CASE("Kinect intrinsics scale with the resolution", "[synth][sensor]")
{
  const CameraIntrinsics full = CameraIntrinsics::kinect(640, 480), half = CameraIntrinsics::kinect(320, 240);
  CHECK(full.fx == 585);
  CHECK(full.cx == 320);
  CHECK(half.fx == 292.5);
  CHECK(half.cx == 159.75);
  CHECK(half.scale() == 0.5);
}

TEST_CASE("Axial noise follows sigma(z) and depths lie on disparity levels", "[synth][sensor]")
{
  const Scene room = synth_test::boxRoom(false);
  SensorParams sp;
  sp.enable_dropout = false;
  sp.static_distortion_px = 0; // tested separately: a fixed bias is not noise
  const CameraIntrinsics cam = CameraIntrinsics::kinect(320, 240);
  const double bf = sp.baseline * sp.disparity_focal_px;
  for (double dist : {1.0, 2.0, 3.0}) {
    double s2 = 0, s1 = 0;
    std::size_t n = 0;
    for (int f = 0; f < 4; ++f) {
      const DepthFrame fr = renderDepth(room, synth_test::frontalPose(4.0 - dist), cam, sp, hashKey(9, f));
      for (std::size_t i = 0; i < fr.depth.size(); ++i) {
        if (fr.depth[i] <= 0 || fr.cos_incidence[i] < 0.97 || fr.primitive[i] != 3)
          continue; // the far wall, frontal
        const double r = fr.depth[i] - fr.true_depth[i];
        s1 += r;
        s2 += r * r;
        ++n;
        // Quantisation: bf / z is a multiple of 1/8 pixel.
        const double levels = bf / fr.depth[i] * sp.disparity_subpixel;
        REQUIRE(std::abs(levels - std::round(levels)) < 2e-3 * levels);
      }
    }
    REQUIRE(n > 50000);
    const double mean = s1 / n, sd = std::sqrt(s2 / n - mean * mean);
    const double model = axialSigma(sp, dist);
    INFO("distance " << dist << ": sd " << sd << " model " << model << " mean " << mean);
    CHECK(sd == Approx(model).epsilon(0.15));
    CHECK(std::abs(mean) < 0.25 * model);
  }
  // Without noise the measured depth is the exact depth.
  SensorParams ideal;
  ideal.enable_noise = false;
  ideal.enable_dropout = false;
  const DepthFrame fr = renderDepth(room, synth_test::frontalPose(1.5), cam, ideal, 1);
  for (std::size_t i = 0; i < fr.depth.size(); ++i)
    REQUIRE(fr.depth[i] == fr.true_depth[i]);
}

TEST_CASE("Missing data: range limits, projector shadow on the left of objects, plausible totals", "[synth][sensor]")
{
  const Scene room = synth_test::boxRoom(true);
  const CameraIntrinsics cam = CameraIntrinsics::kinect(320, 240);
  SensorParams sp;
  sp.enable_noise = false;
  sp.edge_dropout = 0;
  sp.flying_pixel = 0;
  sp.hole_fraction = 0;
  sp.random_dropout = 0;
  sp.right_border_px = 0;
  // Camera 2 m in front of the wall, box 0.8 m in front of the wall: the projector sits at +x, so
  // the wall just left of the box (in the image) is not lit by the pattern.
  const DepthFrame fr = renderDepth(room, synth_test::frontalPose(2.0), cam, sp, 3);
  const int v = cam.height / 2;
  int box_l = -1, box_r = -1;
  for (int u = 0; u < cam.width; ++u)
    if (fr.primitive[v * cam.width + u] == 6) {
      if (box_l < 0)
        box_l = u;
      box_r = u;
    }
  REQUIRE(box_l > 10);
  REQUIRE(box_r < cam.width - 10);
  int left_missing = 0, right_missing = 0;
  for (int k = 1; k <= 8; ++k) {
    left_missing += fr.depth[v * cam.width + box_l - k] == 0;
    right_missing += fr.depth[v * cam.width + box_r + k] == 0;
  }
  // Shadow width f b (1/z_box - 1/z_wall) = 292.5 * 0.075 * (1/1.0 - 1/2.0) ~ 11 px at 320x240.
  CHECK(left_missing >= 6);
  CHECK(right_missing == 0);
  for (std::size_t i = 0; i < fr.depth.size(); ++i)
    if (fr.depth[i] > 0)
      REQUIRE((fr.depth[i] >= sp.min_range && fr.depth[i] <= sp.max_range));

  // All effects on a generated kitchen view: a realistic share of missing pixels (real 7-Scenes
  // frames: about 10 %).
  const Scene scene = SceneGenerator(SceneParams(), 2).makeScene(0);
  DatasetParams dp;
  dp.fragments_per_scene = 3;
  dp.frames_per_fragment = 1;
  const auto clips = planClips(scene, dp, 2);
  double invalid = 0;
  for (const auto& c : clips)
    invalid += 1.0 - renderDepth(scene, c[0], cam, SensorParams(), 5).validFraction();
  invalid /= clips.size();
  CHECK(invalid > 0.03);
  CHECK(invalid < 0.35);
}

TEST_CASE("The static distortion is a fixed per-sensor bias", "[synth][sensor]")
{
  const Scene room = synth_test::boxRoom(false);
  const CameraIntrinsics cam = CameraIntrinsics::kinect(160, 120);
  SensorParams sp;
  sp.enable_dropout = false;
  sp.disparity_subpixel = 0;
  sp.sigma_a = 1e-9; // noise-free apart from the bias
  sp.sigma_b = 0;
  sp.sigma_angle = 0;
  const DepthFrame a = renderDepth(room, synth_test::frontalPose(1.0), cam, sp, 1);
  const DepthFrame b = renderDepth(room, synth_test::frontalPose(1.0), cam, sp, 2);
  double s2 = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.depth.size(); ++i) {
    if (a.depth[i] <= 0 || b.depth[i] <= 0 || a.primitive[i] != 3 || b.primitive[i] != 3)
      continue;
    REQUIRE(std::abs(a.depth[i] - b.depth[i]) < 1e-4f); // same bias in two frames with different noise keys
    const double r = a.depth[i] - a.true_depth[i];
    s2 += r * r;
    ++n;
  }
  // 0.025 px RMS of disparity at 3 m: about 0.025 * 9 / 43.9 = 5 mm.
  const double rms = std::sqrt(s2 / n);
  CHECK(rms > 1e-3);
  CHECK(rms < 1.2e-2);
}

TEST_CASE("Rendering does not depend on the number of threads", "[synth][sensor]")
{
  const Scene scene = SceneGenerator(SceneParams(), 4).makeScene(1);
  Eigen::Matrix4d pose;
  Rng rng(3);
  REQUIRE(sampleViewpoint(scene, TrajectoryParams(), rng, pose));
  const CameraIntrinsics cam = CameraIntrinsics::kinect(320, 240);
#ifdef _OPENMP
  const int old = omp_get_max_threads();
  omp_set_num_threads(1);
#endif
  const DepthFrame a = renderDepth(scene, pose, cam, SensorParams(), 77);
#ifdef _OPENMP
  omp_set_num_threads(2);
#endif
  const DepthFrame b = renderDepth(scene, pose, cam, SensorParams(), 77);
#ifdef _OPENMP
  omp_set_num_threads(old);
#endif
  REQUIRE(a.depth == b.depth);
  REQUIRE(a.primitive == b.primitive);
  const DepthFrame c = renderDepth(scene, pose, cam, SensorParams(), 78);
  CHECK(a.depth != c.depth);
}
