// Objects that fill a room up to its object count besides the main furniture: floor lamps,
// plants, bins, stacked boxes, pillars; and the radiators that go below windows.
#include "room_builder.h"

#include <algorithm>
#include <cmath>

namespace pcl_dgr {
namespace synth {
namespace detail {

Obj RoomBuilder::floorLamp()
{
  Obj o;
  const double r = rng_.uniform(0.12, 0.18), ph = rng_.uniform(1.25, 1.6);
  o.half = Vec2(r, r);
  cyl(o, Vec3(0, 0, 0.012), r, 0.012);
  cyl(o, Vec3(0, 0, ph / 2), 0.012, ph / 2);
  const double sr = rng_.uniform(0.14, 0.25), sh = rng_.uniform(0.2, 0.35);
  if (rng_.bernoulli(0.7))
    cyl(o, Vec3(0, 0, ph + sh / 2 - 0.05), sr, sh / 2);
  else
    ell(o, Vec3(0, 0, ph + 0.05), Vec3(sr, sr, sh / 2));
  o.half = Vec2(std::max(r, sr), std::max(r, sr));
  o.height = ph + sh;
  return o;
}

Obj RoomBuilder::plant()
{
  Obj o;
  const double pr = rng_.uniform(0.1, 0.2), ph = rng_.uniform(0.2, 0.45);
  cyl(o, Vec3(0, 0, ph / 2), pr, ph / 2);
  const int leaves = rng_.uniformInt(2, 6);
  double ext = pr;
  for (int k = 0; k < leaves; ++k) {
    const double a = rng_.uniform(0, 2 * kPi), rr = rng_.uniform(0, pr);
    const Vec3 radii(rng_.uniform(0.08, 0.25), rng_.uniform(0.08, 0.25), rng_.uniform(0.1, 0.3));
    const Vec3 c(rr * std::cos(a), rr * std::sin(a), ph + radii.z() * 0.8 + rng_.uniform(0, 0.3));
    ell(o, c, radii, Material::Diffuse, rotZ(a));
    ext = std::max(ext, rr + std::max(radii.x(), radii.y()));
  }
  o.half = Vec2(ext, ext);
  o.height = ph + 0.9;
  return o;
}

Obj RoomBuilder::bin()
{
  Obj o;
  if (rng_.bernoulli(0.7)) {
    const double r = rng_.uniform(0.12, 0.2), h = rng_.uniform(0.28, 0.55);
    cyl(o, Vec3(0, 0, h / 2), r, h / 2);
    o.half = Vec2(r, r);
    o.height = h;
  } else {
    const double w = rng_.uniform(0.22, 0.4), d = rng_.uniform(0.2, 0.35), h = rng_.uniform(0.3, 0.6);
    boxMinMax(o, Vec3(-w / 2, -d / 2, 0), Vec3(w / 2, d / 2, h));
    o.half = Vec2(w / 2, d / 2);
    o.height = h;
  }
  return o;
}

Obj RoomBuilder::pillar()
{
  Obj o;
  if (rng_.bernoulli(0.5)) {
    const double r = rng_.uniform(0.12, 0.3);
    cyl(o, Vec3(0, 0, H_ / 2), r, H_ / 2);
    o.half = Vec2(r, r);
  } else {
    const double a = rng_.uniform(0.25, 0.5), b = rng_.uniform(0.25, 0.5);
    boxMinMax(o, Vec3(-a / 2, -b / 2, 0), Vec3(a / 2, b / 2, H_));
    o.half = Vec2(a / 2, b / 2);
  }
  o.height = H_;
  return o;
}

Obj RoomBuilder::boxes()
{
  Obj o;
  const int n = rng_.uniformInt(1, 4);
  double z = 0, hx = 0.15, hy = 0.15;
  double w = rng_.uniform(0.3, 0.65), d = rng_.uniform(0.25, 0.5);
  for (int k = 0; k < n; ++k) {
    const double h = rng_.uniform(0.15, 0.45);
    const double yaw = rng_.uniform(-0.3, 0.3);
    box(o, Vec3(rng_.uniform(-0.03, 0.03), rng_.uniform(-0.03, 0.03), z + h / 2), Vec3(w / 2, d / 2, h / 2),
        Material::Diffuse, rotZ(yaw));
    hx = std::max(hx, 0.5 * (std::abs(w * std::cos(yaw)) + std::abs(d * std::sin(yaw))) + 0.03);
    hy = std::max(hy, 0.5 * (std::abs(w * std::sin(yaw)) + std::abs(d * std::cos(yaw))) + 0.03);
    z += h;
    w *= rng_.uniform(0.7, 1.0);
    d *= rng_.uniform(0.7, 1.0);
  }
  o.half = Vec2(hx, hy);
  o.height = z;
  return o;
}

Obj RoomBuilder::radiator(double w)
{
  Obj o;
  const double h = rng_.uniform(0.4, 0.6), z0 = rng_.uniform(0.1, 0.18);
  o.half = Vec2(w / 2, 0.06);
  o.height = z0 + h;
  const int fins = std::max(3, static_cast<int>(w / rng_.uniform(0.05, 0.1)));
  const double fw = w / fins;
  for (int k = 0; k < fins; ++k)
    boxMinMax(o, Vec3(-w / 2 + k * fw + 0.005, -0.04, z0), Vec3(-w / 2 + (k + 1) * fw - 0.005, 0.04, z0 + h));
  boxMinMax(o, Vec3(-w / 2, -0.01, z0 + 0.03), Vec3(w / 2, 0.01, z0 + h - 0.03));
  return o;
}

} // namespace detail
} // namespace synth
} // namespace pcl_dgr
