// Things on the walls (pictures, clocks, wall shelves with clutter, screens, switches) and on
// the ceiling (lights). Wall items avoid openings, each other, and furniture in front of them.
#include "room_builder.h"

#include <algorithm>
#include <cmath>

namespace pcl_dgr {
namespace synth {
namespace detail {

bool RoomBuilder::wallSpotFree(int w, double s0, double s1, double z0, double z1) const
{
  const double L = wall(w).length;
  if (s0 < 0.1 || s1 > L - 0.1 || z0 < 0.05 || z1 > H_ - 0.05)
    return false;
  for (const Opening& o : openings_)
    if (o.wall == w && s0 < o.s1 + 0.1 && s1 > o.s0 - 0.1 && z0 < o.z1 + 0.1 && z1 > o.z0 - 0.1)
      return false;
  // Not behind furniture that reaches this height.
  Footprint f;
  const Vec3 c = wallPoint(w, 0.5 * (s0 + s1), 0, 0.05);
  f.c = Vec2(c.x(), c.y());
  f.h = Vec2(0.5 * (s1 - s0), 0.05);
  f.yaw = std::atan2(wall(w).t.y(), wall(w).t.x());
  for (const Footprint& p : placed_)
    if (p.height > z0 - 0.05 && overlaps(f, p, 0.02))
      return false;
  for (const WallItem& it : wall_items_)
    if (it.wall == w && s0 < it.s1 + 0.05 && s1 > it.s0 - 0.05 && z0 < it.z1 + 0.05 && z1 > it.z0 - 0.05)
      return false;
  return true;
}

void RoomBuilder::wallDecor()
{
  const int n = rng_.uniformInt(2, 8);
  for (int k = 0, attempt = 0; k < n && attempt < 60; ++attempt) {
    const int w = rng_.uniformInt(0, 3);
    const double L = wall(w).length;
    const double u = rng_.uniform();
    double ww, hh, zc, th;
    int kind;
    if (u < 0.55) {
      kind = 0;
      ww = rng_.uniform(0.2, 1.0);
      hh = rng_.uniform(0.2, 0.8);
      zc = rng_.uniform(1.1, 1.8);
      th = rng_.uniform(0.015, 0.04);
    } else if (u < 0.65) {
      kind = 1;
      ww = hh = 2 * rng_.uniform(0.12, 0.2);
      zc = rng_.uniform(1.7, 2.1);
      th = 0.04;
    } else if (u < 0.78) {
      kind = 2;
      ww = rng_.uniform(0.5, 1.1);
      hh = 0.3;
      zc = rng_.uniform(1.2, 1.8);
      th = rng_.uniform(0.18, 0.28);
    } else if (u < 0.88) {
      kind = 3;
      ww = rng_.uniform(0.8, 1.4);
      hh = ww * 0.58;
      zc = rng_.uniform(1.1, 1.6);
      th = 0.05;
    } else {
      kind = 4;
      ww = 0.08;
      hh = 0.08;
      zc = rng_.bernoulli(0.5) ? 1.1 : 0.3;
      th = 0.01;
    }
    const double s = rng_.uniform(ww / 2 + 0.1, std::max(ww / 2 + 0.11, L - ww / 2 - 0.1));
    if (!wallSpotFree(w, s - ww / 2, s + ww / 2, zc - hh / 2, zc + hh / 2))
      continue;
    const Mat3 r = rotZ(std::atan2(wall(w).t.y(), wall(w).t.x()));
    auto put = [&](double ds, double dz, double off, const Vec3& half, Material m) {
      Primitive p = makePrim(Shape::Box, wallPoint(w, s + ds, zc + dz, off), half, r, m);
      p.object_id = next_id_;
      scene_.primitives.push_back(p);
    };
    if (kind == 0) {
      put(0, 0, th / 2, Vec3(ww / 2, th / 2, hh / 2), Material::Diffuse);
      if (rng_.bernoulli(0.5))
        put(0, 0, th + 0.002, Vec3(ww / 2 - 0.04, 0.004, hh / 2 - 0.04), Material::Diffuse);
    } else if (kind == 1) {
      Primitive p = makePrim(Shape::Cylinder, wallPoint(w, s, zc, th / 2), Vec3(ww / 2, ww / 2, th / 2),
                             r * rotX(kPi / 2), Material::Diffuse);
      p.object_id = next_id_;
      scene_.primitives.push_back(p);
    } else if (kind == 2) {
      put(0, -hh / 2 + 0.012, th / 2, Vec3(ww / 2, th / 2, 0.012), Material::Diffuse);
      Support sp;
      sp.top = wallPoint(w, s, zc - hh / 2 + 0.024, th / 2);
      sp.half = Vec2(ww / 2 - 0.02, th / 2 - 0.02);
      sp.yaw = std::atan2(wall(w).t.y(), wall(w).t.x());
      sp.clearance = 0.3;
      clutter(sp);
    } else if (kind == 3) {
      put(0, 0, th / 2, Vec3(ww / 2, th / 2, hh / 2), Material::Diffuse);
      put(0, 0, th + 0.002, Vec3(ww / 2 - 0.015, 0.002, hh / 2 - 0.015), Material::Absorbing);
    } else {
      put(0, 0, th / 2, Vec3(ww / 2, th / 2, hh / 2), Material::Diffuse);
    }
    wall_items_.push_back({w, s - ww / 2, s + ww / 2, zc - hh / 2, zc + hh / 2});
    ++next_id_;
    ++k;
  }
}

void RoomBuilder::ceilingLights()
{
  if (!has_ceiling_)
    return;
  const int n = rng_.uniformInt(0, 3);
  for (int k = 0; k < n; ++k) {
    const Vec3 c(rng_.uniform(0.5, W_ - 0.5), rng_.uniform(0.5, D_ - 0.5), H_);
    Primitive p;
    if (rng_.bernoulli(0.5)) {
      const double r = rng_.uniform(0.12, 0.3), h = rng_.uniform(0.04, 0.12);
      p = makePrim(Shape::Cylinder, c - Vec3(0, 0, h / 2), Vec3(r, r, h / 2), Mat3::Identity(), Material::Diffuse);
    } else {
      const double drop = rng_.uniform(0.4, std::max(0.45, H_ - 2.2));
      Primitive cord = makePrim(Shape::Cylinder, c - Vec3(0, 0, drop / 2), Vec3(0.006, 0.006, drop / 2),
                                Mat3::Identity(), Material::Diffuse);
      cord.object_id = next_id_;
      scene_.primitives.push_back(cord);
      const double r = rng_.uniform(0.12, 0.25);
      p = makePrim(Shape::Ellipsoid, c - Vec3(0, 0, drop + r * 0.4), Vec3(r, r, r * 0.5), Mat3::Identity(),
                   Material::Diffuse);
    }
    p.object_id = next_id_++;
    scene_.primitives.push_back(p);
  }
}

} // namespace detail
} // namespace synth
} // namespace pcl_dgr
