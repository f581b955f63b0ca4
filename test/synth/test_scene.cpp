// Analytic ray casting, the BVH, and the room generator.
#include "synth_test_util.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <set>

using namespace pcl_dgr::synth;

namespace {

Scene single(const Primitive& p)
{
  Scene s;
  s.primitives.push_back(p);
  s.room_size = Eigen::Vector3d(10, 10, 10);
  s.build();
  return s;
}

Primitive prim(Shape shape, const Eigen::Vector3d& c, const Eigen::Vector3d& h,
               const Eigen::Matrix3d& r = Eigen::Matrix3d::Identity())
{
  Primitive p;
  p.shape = shape;
  p.center = c;
  p.half_size = h;
  p.rotation = r;
  return p;
}

} // namespace

TEST_CASE("Ray-primitive intersections are exact", "[synth][scene]")
{
  RayHit h;
  const Eigen::Vector3f o(0, 0, 0);
  SECTION("box, rotated about z")
  {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Scene s = single(prim(Shape::Box, Eigen::Vector3d(0, 0, 2), Eigen::Vector3d(0.5, 0.4, 0.3), r));
    REQUIRE(s.intersect(o, Eigen::Vector3f(0, 0, 1), 1e-3f, 10.f, h));
    CHECK(h.t == Approx(1.7).margin(1e-5));
    CHECK(h.normal.z() == Approx(-1.0f).margin(1e-5));
    CHECK_FALSE(s.intersect(o, Eigen::Vector3f(1, 0, 0), 1e-3f, 10.f, h));
  }
  SECTION("cylinder side and cap")
  {
    const Scene s = single(prim(Shape::Cylinder, Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(0.5, 0.5, 1.0)));
    REQUIRE(s.intersect(o, Eigen::Vector3f(1, 0, 0), 1e-3f, 10.f, h));
    CHECK(h.t == Approx(1.5).margin(1e-5));
    CHECK(h.normal.x() == Approx(-1.0f).margin(1e-5));
    REQUIRE(s.intersect(Eigen::Vector3f(2, 0, 3), Eigen::Vector3f(0, 0, -1), 1e-3f, 10.f, h));
    CHECK(h.t == Approx(2.0).margin(1e-5));
    CHECK(h.normal.z() == Approx(1.0f).margin(1e-5));
  }
  SECTION("ellipsoid, with a direction that is not unit length")
  {
    const Scene s = single(prim(Shape::Ellipsoid, Eigen::Vector3d(0, 3, 0), Eigen::Vector3d(0.2, 0.5, 0.3)));
    REQUIRE(s.intersect(o, Eigen::Vector3f(0, 2, 0), 1e-3f, 10.f, h));
    CHECK(h.t == Approx(1.25).margin(1e-5)); // hits y = 2.5 at t * 2
    CHECK(h.normal.y() == Approx(-1.0f).margin(1e-5));
  }
  SECTION("quad with a hole")
  {
    Primitive q = prim(Shape::Quad, Eigen::Vector3d(0, 0, 2), Eigen::Vector3d(1, 1, 0));
    q.holes.push_back(Rect2{-0.2, -0.2, 0.2, 0.2});
    const Scene s = single(q);
    CHECK_FALSE(s.intersect(o, Eigen::Vector3f(0, 0, 1), 1e-3f, 10.f, h));
    REQUIRE(s.intersect(o, Eigen::Vector3f(0.25f, 0, 1), 1e-3f, 10.f, h));
    CHECK(h.t == Approx(2.0).margin(1e-5));
    CHECK(h.normal.z() == Approx(-1.0f).margin(1e-5)); // faces the ray
    CHECK(q.surfaceDistance(Eigen::Vector3d(0, 0, 2)) == Approx(0.2).margin(1e-9));
    CHECK(q.surfaceDistance(Eigen::Vector3d(0.5, 0, 2.3)) == Approx(0.3).margin(1e-9));
  }
}

TEST_CASE("BVH ray casting agrees with brute force on generated rooms", "[synth][scene]")
{
  const SceneGenerator gen(SceneParams(), 5);
  for (int si = 0; si < 2; ++si) {
    const Scene scene = gen.makeScene(si);
    std::vector<Scene> singles;
    for (const Primitive& p : scene.primitives)
      singles.push_back(single(p));
    Rng rng(si + 100);
    int hits = 0;
    for (int k = 0; k < 600; ++k) {
      const Eigen::Vector3f o(static_cast<float>(rng.uniform(0.3, scene.room_size.x() - 0.3)),
                              static_cast<float>(rng.uniform(0.3, scene.room_size.y() - 0.3)),
                              static_cast<float>(rng.uniform(1.0, 2.0)));
      const Eigen::Vector3f d(static_cast<float>(rng.normal()), static_cast<float>(rng.normal()),
                              static_cast<float>(rng.normal()));
      RayHit h;
      const bool hit = scene.intersect(o, d, 1e-3f, 50.f, h);
      float best = 50.f;
      int best_i = -1;
      for (std::size_t i = 0; i < singles.size(); ++i) {
        RayHit hi;
        if (singles[i].intersect(o, d, 1e-3f, 50.f, hi) && hi.t < best) {
          best = hi.t;
          best_i = static_cast<int>(i);
        }
      }
      REQUIRE(hit == (best_i >= 0));
      if (!hit)
        continue;
      ++hits;
      CHECK(h.t == Approx(best).margin(1e-5));
      CHECK(scene.occluded(o, d, 1e-3f, h.t * 1.001f));
      CHECK_FALSE(scene.occluded(o, d, 1e-3f, h.t * 0.999f));
      // The hit point lies on the surface of the primitive that was hit.
      const Eigen::Vector3d x = (o + d * h.t).cast<double>();
      CHECK(scene.primitives[h.primitive].surfaceDistance(x) < 1e-4);
    }
    CHECK(hits > 300); // openings and rooms without a ceiling let some rays out
  }
}

TEST_CASE("Room generation is deterministic, varied and stays inside the room", "[synth][scene]")
{
  const SceneGenerator gen(SceneParams(), 11);
  const Scene a = gen.makeScene(3), b = gen.makeScene(3), c = gen.makeScene(4);
  REQUIRE(a.primitives.size() == b.primitives.size());
  for (std::size_t i = 0; i < a.primitives.size(); ++i) {
    REQUIRE(a.primitives[i].center == b.primitives[i].center);
    REQUIRE(a.primitives[i].half_size == b.primitives[i].half_size);
  }
  CHECK((a.primitives.size() != c.primitives.size() || a.room_size != c.room_size));
  std::set<int> types;
  std::set<Shape> shapes;
  for (int i = 0; i < 16; ++i) {
    const Scene s = gen.makeScene(i);
    types.insert(static_cast<int>(s.room_type));
    for (int d = 0; d < 3; ++d) {
      CHECK(s.room_size[d] >= SceneParams().min_size[d]);
      CHECK(s.room_size[d] <= SceneParams().max_size[d]);
    }
    CHECK(s.num_objects >= 5);
    for (const Primitive& p : s.primitives) {
      shapes.insert(p.shape);
      if (p.object_id < 0)
        continue; // the shell (corridors behind doors lie outside the room)
      const Eigen::AlignedBox3d bb = p.bounds();
      CHECK(bb.min().x() > -0.05);
      CHECK(bb.min().y() > -0.05);
      CHECK(bb.min().z() > -1e-6);
      CHECK(bb.max().x() < s.room_size.x() + 0.05);
      CHECK(bb.max().y() < s.room_size.y() + 0.05);
      CHECK(bb.max().z() < s.room_size.z() + 1e-6);
    }
  }
  CHECK(types.size() == 4);
  CHECK(shapes.size() == 4);
}
