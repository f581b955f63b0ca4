// Object scans: determinism, object sizes, ground truth of the view pairs, overlap range.
#include <pcl_dgr/synth/synth.h>

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace pcl_dgr::synth;

namespace {

/// Small enough for a unit test (a fraction of a second): 3 objects, 6 views at 320 x 240.
ObjectScanParams tinyParams(bool noise = true)
{
  ObjectScanParams p;
  p.num_objects = 3;
  p.views_per_object = 6;
  p.num_pairs = 10;
  p.camera = CameraIntrinsics::kinect(320, 240);
  p.min_points = 500;
  p.noise = noise;
  return p;
}

const ObjectScanDataset& tinyDataset(bool noise)
{
  static const ObjectScanDataset with_noise = [] {
    ObjectScanParams p = tinyParams(true);
    p.threads = 2;
    return generateObjectScans(p, 77);
  }();
  static const ObjectScanDataset without_noise = [] {
    ObjectScanParams p = tinyParams(false);
    p.threads = 2;
    return generateObjectScans(p, 77);
  }();
  return noise ? with_noise : without_noise;
}

bool samePoints(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b)
{
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Eigen::Vector3f)) == 0);
}

void requireIdentical(const ObjectScanDataset& a, const ObjectScanDataset& b)
{
  REQUIRE(a.views.size() == b.views.size());
  for (std::size_t i = 0; i < a.views.size(); ++i) {
    REQUIRE(a.views[i].scene == b.views[i].scene);
    REQUIRE(a.views[i].index == b.views[i].index);
    REQUIRE(samePoints(a.views[i].points, b.views[i].points));
    REQUIRE(a.views[i].pose == b.views[i].pose);
  }
  REQUIRE(a.pairs.size() == b.pairs.size());
  for (std::size_t i = 0; i < a.pairs.size(); ++i) {
    REQUIRE(a.pairs[i].source == b.pairs[i].source);
    REQUIRE(a.pairs[i].target == b.pairs[i].target);
    REQUIRE(a.pairs[i].transform == b.pairs[i].transform);
    REQUIRE(a.pairs[i].overlap == b.pairs[i].overlap);
  }
  for (std::size_t o = 0; o < a.objects.size(); ++o)
    REQUIRE(a.objects[o].size == b.objects[o].size);
}

} // namespace

TEST_CASE("object scans: validate() accepts the defaults and rejects bad parameters", "[synth][objects]")
{
  CHECK(validate(ObjectScanParams{}).empty());
  auto bad = [](auto change) {
    ObjectScanParams p;
    change(p);
    return !validate(p).empty();
  };
  CHECK(bad([](ObjectScanParams& p) { p.num_objects = 0; }));
  CHECK(bad([](ObjectScanParams& p) { p.views_per_object = 1; }));
  CHECK(bad([](ObjectScanParams& p) { p.min_size = 0; }));
  CHECK(bad([](ObjectScanParams& p) {
    p.min_size = 0.5;
    p.max_size = 0.2;
  }));
  CHECK(bad([](ObjectScanParams& p) {
    p.min_overlap = 0.9;
    p.max_overlap = 0.3;
  }));
  CHECK(bad([](ObjectScanParams& p) { p.max_overlap = 1.5; }));
  CHECK(bad([](ObjectScanParams& p) { p.num_pairs = -1; }));
  CHECK(bad([](ObjectScanParams& p) {
    p.min_elevation_deg = 50;
    p.max_elevation_deg = 10;
  }));
  CHECK(bad([](ObjectScanParams& p) {
    p.min_fill = 0.9;
    p.max_fill = 0.4;
  }));
  CHECK(bad([](ObjectScanParams& p) { p.frames_per_view = 0; }));
  CHECK(bad([](ObjectScanParams& p) { p.build_size = 5; }));
  CHECK(bad([](ObjectScanParams& p) { p.camera.width = 2; }));
  CHECK(bad([](ObjectScanParams& p) { p.threads = -1; }));
  ObjectScanParams p;
  p.num_objects = 0;
  CHECK_THROWS_AS(generateObjectScans(p, 1), std::invalid_argument);
}

TEST_CASE("object scans: objects have the drawn size, within the range, and 5-15 parts", "[synth][objects]")
{
  ObjectScanParams p;
  p.min_size = 0.12;
  p.max_size = 0.45;
  int plinths = 0;
  for (int i = 0; i < 60; ++i) {
    const ScannedObject o = makeObject(p, 3, i);
    CHECK(o.size >= p.min_size);
    CHECK(o.size <= p.max_size);
    CHECK(o.extent.maxCoeff() == Approx(o.size).epsilon(1e-9));
    CHECK(o.scale == Approx(o.size / p.build_size));
    CHECK(o.parts >= 5);
    CHECK(o.parts <= 15);
    CHECK(o.scene.built());
    plinths += o.plinth;
    // Same (seed, index) -> the same object.
    const ScannedObject again = makeObject(p, 3, i);
    CHECK(again.size == o.size);
    CHECK(again.parts == o.parts);
    CHECK(again.scene.primitives.front().center == o.scene.primitives.front().center);
  }
  CHECK(plinths > 15); // about 65 % stand on a plinth or a disc
  CHECK(plinths < 55);
}

TEST_CASE("object scans: same seed gives identical data, whatever the thread count", "[synth][objects]")
{
  const ObjectScanDataset& a = tinyDataset(true);
  REQUIRE(a.views.size() > 10);
  REQUIRE(!a.pairs.empty());
  ObjectScanParams p = tinyParams(true);
  p.threads = 1;
  requireIdentical(a, generateObjectScans(p, 77));
  p.threads = 2;
  requireIdentical(a, generateObjectScans(p, 77));
  const ObjectScanDataset other = generateObjectScans(p, 78);
  REQUIRE(!other.views.empty());
  CHECK(!samePoints(other.views.front().points, a.views.front().points));
}

TEST_CASE("object scans: views are range scans at object scale", "[synth][objects]")
{
  const ObjectScanDataset& d = tinyDataset(true);
  const ObjectScanParams p = tinyParams(true);
  for (const Fragment& f : d.views) {
    const ScannedObject& o = d.objects[f.scene];
    CHECK(f.points.size() >= p.min_points);
    // The camera is 1-2.2 m from the object at build scale, so about 1.5-3.2 sizes away.
    const double dist = f.pose.topRightCorner<3, 1>().norm() / o.size;
    CHECK(dist > 1.2);
    CHECK(dist < 3.5);
    // Points in front of the camera, within the object's reach.
    for (std::size_t i = 0; i < f.points.size(); i += 97) {
      CHECK(f.points[i].z() > 0);
      const Eigen::Vector3d w = (f.pose * f.points[i].cast<double>().homogeneous()).head<3>();
      CHECK(w.norm() < 1.2 * o.size);
    }
  }
  CHECK(d.spacing_build > 0.001);
  CHECK(d.spacing_build < 0.01);
  CHECK(d.threshold_build == Approx(2.5 * d.spacing_build));
}

TEST_CASE("object scans: exact ground truth without noise", "[synth][objects]")
{
  const ObjectScanDataset& d = tinyDataset(false);
  REQUIRE(!d.pairs.empty());
  // Every point lies on the analytic surface of its object (build scale), through its view pose.
  for (const Fragment& f : d.views) {
    const ScannedObject& o = d.objects[f.scene];
    for (std::size_t i = 0; i < f.points.size(); i += 211) {
      const Eigen::Vector3d w = (f.pose * f.points[i].cast<double>().homogeneous()).head<3>() / o.scale;
      CHECK(o.scene.surfaceDistance(w) < 1e-4);
    }
  }
  int checked = 0;
  for (const FragmentPair& pr : d.pairs) {
    const Fragment& s = d.views[pr.source];
    const Fragment& t = d.views[pr.target];
    REQUIRE(s.scene == t.scene);
    CHECK((pr.transform - t.pose.inverse() * s.pose).cwiseAbs().maxCoeff() < 1e-12);
    if (pr.overlap < 0.6)
      continue;
    // Median nearest-neighbour distance after T: below 1.5 x the spacing (the median source
    // point lies in the overlap, where the views sample the same surface).
    const double spacing = d.objects[s.scene].spacing;
    const PointGrid grid(t.points, 5 * spacing);
    std::vector<float> nn;
    for (const Eigen::Vector3f& q : s.points)
      nn.push_back(grid.nearestDistance((pr.transform * q.cast<double>().homogeneous()).head<3>().cast<float>(),
                                        static_cast<float>(5 * spacing)));
    std::nth_element(nn.begin(), nn.begin() + nn.size() / 2, nn.end());
    CHECK(nn[nn.size() / 2] < 1.5 * spacing);
    ++checked;
  }
  CHECK(checked > 0);
}

TEST_CASE("object scans: pair overlaps lie in the range and match their definition", "[synth][objects]")
{
  for (bool noise : {true, false}) {
    const ObjectScanDataset& d = tinyDataset(noise);
    const ObjectScanParams p = tinyParams(noise);
    CHECK(d.pairs.size() <= static_cast<std::size_t>(p.num_pairs));
    CHECK(d.pairs.size() >= static_cast<std::size_t>(p.num_pairs) / 2);
    for (const FragmentPair& pr : d.pairs) {
      CHECK(pr.overlap >= p.min_overlap);
      CHECK(pr.overlap <= p.max_overlap);
      CHECK(pr.source != pr.target);
      // Recomputed at object scale with the object's threshold (the selection ran at build
      // scale: the same up to float rounding).
      const ScannedObject& o = d.objects[d.views[pr.source].scene];
      CHECK(computeOverlap(d.views[pr.source].points, d.views[pr.target].points, pr.transform, o.overlap_threshold) ==
            Approx(pr.overlap).margin(0.005));
    }
  }
}

TEST_CASE("object scans: fused views (several jittered frames) keep the ground truth", "[synth][objects]")
{
  ObjectScanParams p = tinyParams(false);
  p.num_objects = 1;
  p.views_per_object = 4;
  p.num_pairs = 2;
  p.frames_per_view = 3;
  p.min_overlap = 0.1;
  const ObjectScanDataset d = generateObjectScans(p, 9);
  REQUIRE(!d.views.empty());
  for (const Fragment& f : d.views) {
    CHECK(f.frame_poses.size() == 3);
    const ScannedObject& o = d.objects[f.scene];
    std::vector<double> dist;
    for (std::size_t i = 0; i < f.points.size(); i += 53)
      dist.push_back(o.scene.surfaceDistance((f.pose * f.points[i].cast<double>().homogeneous()).head<3>() / o.scale));
    std::sort(dist.begin(), dist.end());
    // Voxel averages of exact samples lie within about a voxel of the surface.
    CHECK(dist[dist.size() / 2] < 0.5 * p.fusion_voxel);
  }
}

TEST_CASE("object scans in clutter: a fused model of the object against a wider view of it among other objects",
          "[synth][objects]")
{
  ObjectScanParams p = tinyParams(false);
  p.clutter_objects = 4;
  p.threads = 2;
  const ObjectScanDataset d = generateObjectScans(p, 31);
  REQUIRE(!d.pairs.empty());
  ObjectScanParams one = p;
  one.threads = 1;
  requireIdentical(d, generateObjectScans(one, 31));
  const ObjectScanDataset alone = generateObjectScans(tinyParams(false), 31);
  for (const FragmentPair& pr : d.pairs) {
    const Fragment& s = d.views[pr.source];
    const Fragment& t = d.views[pr.target];
    const ScannedObject& o = d.objects[s.scene];
    REQUIRE(t.scene == s.scene);
    CHECK(s.start_kind == "model");
    CHECK(t.start_kind == "cluttered");
    CHECK((pr.transform - t.pose.inverse() * s.pose).cwiseAbs().maxCoeff() < 1e-12);
    // Exact samples: the model on the object alone, the target on the object, the table or the clutter.
    int off_object = 0, sampled = 0;
    for (std::size_t i = 0; i < t.points.size(); i += 101, ++sampled) {
      const Eigen::Vector3d w = (t.pose * t.points[i].cast<double>().homogeneous()).head<3>() / o.scale;
      CHECK(o.cluttered.surfaceDistance(w) < 1e-4);
      off_object += o.scene.surfaceDistance(w) > 0.01 ? 1 : 0;
    }
    CHECK(off_object > sampled / 3);
    for (std::size_t i = 0; i < s.points.size(); i += 101)
      CHECK(o.scene.surfaceDistance((s.pose * s.points[i].cast<double>().homogeneous()).head<3>() / o.scale) < 1e-4);
    // The model holds more of the object than any one view, and the object is in the target.
    CHECK(s.points.size() > alone.views.front().points.size() / 2);
    const double reach = 3 * p.max_pullback * o.spacing;
    const PointGrid grid(t.points, static_cast<float>(reach));
    int near = 0;
    for (const Eigen::Vector3f& q : s.points)
      near += grid.nearestDistance((pr.transform * q.cast<double>().homogeneous()).head<3>().cast<float>(),
                                   static_cast<float>(reach)) < reach;
    CHECK(near > static_cast<int>(s.points.size()) / 10);
  }
  // The object views stay as they are without clutter; the added views come after them.
  REQUIRE(d.views.size() > alone.views.size());
  for (std::size_t i = 0; i < alone.views.size(); ++i)
    REQUIRE(samePoints(d.views[i].points, alone.views[i].points));
}
