// Small objects on every support surface (worktops, tables, shelves) and on the floor between the
// furniture: they give the fragments the small-scale geometry that local features feed on.
#include "room_builder.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace pcl_dgr {
namespace synth {
namespace detail {

namespace {

Mat3 rotY(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }

} // namespace

void RoomBuilder::floorClutter()
{
  const int n = static_cast<int>(std::lround(W_ * D_ * 1.0 * P_.clutter_density * rng_.uniform(0.3, 1.3)));
  for (int k = 0, attempt = 0; k < n && attempt < 6 * n; ++attempt) {
    Obj item;
    if (rng_.bernoulli(0.25)) {
      // A soft bag: a few overlapping ellipsoids.
      const double r = rng_.uniform(0.12, 0.25);
      for (int e = 0; e < rng_.uniformInt(1, 3); ++e) {
        const Vec3 radii(r * rng_.uniform(0.7, 1.0), r * rng_.uniform(0.5, 0.9), r * rng_.uniform(0.5, 0.9));
        ell(item, Vec3(rng_.uniform(-0.3, 0.3) * r, rng_.uniform(-0.3, 0.3) * r, radii.z()), radii);
      }
      item.half = Vec2(1.3 * r, 1.3 * r);
    } else {
      item = clutterItem(rng_.uniform(0.1, 0.6));
      if (item.prims.empty())
        continue;
    }
    Footprint f;
    f.h = item.half;
    f.yaw = rng_.uniform(0, 2 * kPi);
    f.c = Vec2(rng_.uniform(0.1, W_ - 0.1), rng_.uniform(0.1, D_ - 0.1));
    if (!footprintFits(f, -1, 0.03))
      continue;
    commit(item, f.c, f.yaw);
    ++k;
  }
}

void RoomBuilder::clutter(const Support& s)
{
  const double area = 4 * s.half.x() * s.half.y();
  const int n = static_cast<int>(std::lround(area * 30.0 * P_.clutter_density * rng_.uniform(0.4, 1.3)));
  std::vector<Eigen::Vector3d> circles; // local x, y, radius
  const Mat3 r = rotZ(s.yaw);
  for (int attempt = 0; attempt < 3 * n && static_cast<int>(circles.size()) < n; ++attempt) {
    Obj item = clutterItem(s.clearance - 0.01);
    if (item.prims.empty())
      continue;
    const double rad = item.half.norm();
    if (rad > std::min(s.half.x(), s.half.y()))
      continue;
    const double x = rng_.uniform(-s.half.x() + rad, s.half.x() - rad);
    const double y = rng_.uniform(-s.half.y() + rad, s.half.y() - rad);
    bool ok = true;
    for (const Eigen::Vector3d& c : circles)
      if (std::hypot(c.x() - x, c.y() - y) < c.z() + rad + 0.01) {
        ok = false;
        break;
      }
    if (!ok)
      continue;
    circles.emplace_back(x, y, rad);
    const Mat3 ry = r * rotZ(rng_.uniform(0, 2 * kPi));
    const Vec3 pos = s.top + r * Vec3(x, y, 0);
    const int id = next_id_++;
    const bool dark = rng_.bernoulli(P_.dark_probability);
    for (Primitive p : item.prims) {
      p.center = ry * p.center + pos;
      p.rotation = ry * p.rotation;
      p.object_id = id;
      if (dark && p.material == Material::Diffuse)
        p.material = Material::Dark;
      scene_.primitives.push_back(p);
    }
  }
}

Obj RoomBuilder::clutterItem(double max_h)
{
  Obj o;
  const double u = rng_.uniform();
  auto fits = [&](double h) { return h <= max_h; };
  if (u < 0.15) { // mug
    const double r = rng_.uniform(0.035, 0.05), h = rng_.uniform(0.08, 0.12);
    if (!fits(h))
      return o;
    cyl(o, Vec3(0, 0, h / 2), r, h / 2);
    box(o, Vec3(r + 0.012, 0, h / 2), Vec3(0.012, 0.006, h / 3));
    o.half = Vec2(r + 0.025, r);
  } else if (u < 0.3) { // bottle
    const double r = rng_.uniform(0.028, 0.045), h = rng_.uniform(0.16, 0.26), nh = rng_.uniform(0.05, 0.09);
    if (!fits(h + nh))
      return o;
    cyl(o, Vec3(0, 0, h / 2), r, h / 2);
    cyl(o, Vec3(0, 0, h + nh / 2), rng_.uniform(0.01, 0.016), nh / 2);
    o.half = Vec2(r, r);
  } else if (u < 0.42) { // jar, can, vase, pot
    const double r = rng_.uniform(0.03, 0.13), h = rng_.uniform(0.06, 0.3);
    if (!fits(h))
      return o;
    cyl(o, Vec3(0, 0, h / 2), r, h / 2);
    if (rng_.bernoulli(0.3))
      ell(o, Vec3(0, 0, h), Vec3(r * 0.9, r * 0.9, 0.02));
    o.half = Vec2(r, r);
  } else if (u < 0.62) { // boxes: cereal, tissues, books lying flat, electronics
    const double a = rng_.uniform(0.05, 0.32), b = rng_.uniform(0.04, 0.25), h = rng_.uniform(0.02, 0.3);
    if (!fits(h))
      return o;
    boxMinMax(o, Vec3(-a / 2, -b / 2, 0), Vec3(a / 2, b / 2, h));
    o.half = Vec2(a / 2, b / 2);
  } else if (u < 0.72) { // stack of books or magazines
    const int n = rng_.uniformInt(2, 5);
    double z = 0, ext = 0;
    for (int k = 0; k < n; ++k) {
      const double a = rng_.uniform(0.14, 0.3), b = rng_.uniform(0.1, 0.22), h = rng_.uniform(0.01, 0.05);
      if (!fits(z + h))
        break;
      box(o, Vec3(0, 0, z + h / 2), Vec3(a / 2, b / 2, h / 2), Material::Diffuse, rotZ(rng_.uniform(-0.3, 0.3)));
      z += h;
      ext = std::max(ext, 0.5 * std::hypot(a, b));
    }
    o.half = Vec2(ext, ext) / std::sqrt(2.0);
  } else if (u < 0.8) { // bowl with fruit
    const double r = rng_.uniform(0.08, 0.15);
    if (!fits(0.12))
      return o;
    ell(o, Vec3(0, 0, 0.035), Vec3(r, r, 0.035));
    for (int k = 0; k < rng_.uniformInt(0, 4); ++k) {
      const double fr = rng_.uniform(0.03, 0.045), a = rng_.uniform(0, 2 * kPi);
      ell(o, Vec3(0.5 * r * std::cos(a), 0.5 * r * std::sin(a), 0.06 + fr * 0.6), Vec3(fr, fr, fr));
    }
    o.half = Vec2(r, r);
  } else if (u < 0.86) { // ball / fruit / ornament
    const double r = rng_.uniform(0.03, 0.1);
    if (!fits(2 * r))
      return o;
    ell(o, Vec3(0, 0, r), Vec3(r, r, r * rng_.uniform(0.8, 1.0)));
    o.half = Vec2(r, r);
  } else if (u < 0.91) { // plate stack
    const double r = rng_.uniform(0.09, 0.14), h = rng_.uniform(0.015, 0.07);
    if (!fits(h))
      return o;
    cyl(o, Vec3(0, 0, h / 2), r, h / 2);
    o.half = Vec2(r, r);
  } else if (u < 0.95) { // laptop, open
    if (!fits(0.25))
      return o;
    boxMinMax(o, Vec3(-0.16, -0.11, 0), Vec3(0.16, 0.11, 0.018));
    const double tilt = rng_.uniform(0.1, 0.45);
    box(o, Vec3(0, 0.11 + 0.11 * std::sin(tilt), 0.018 + 0.11 * std::cos(tilt)), Vec3(0.16, 0.005, 0.11),
        Material::Diffuse, rotX(-tilt));
    o.half = Vec2(0.17, 0.2);
  } else { // small plant or desk lamp
    if (!fits(0.4))
      return o;
    const double pr = rng_.uniform(0.04, 0.08), ph = rng_.uniform(0.06, 0.14);
    cyl(o, Vec3(0, 0, ph / 2), pr, ph / 2);
    if (rng_.bernoulli(0.5)) {
      ell(o, Vec3(0, 0, ph + 0.08), Vec3(pr * 1.5, pr * 1.5, 0.1));
      o.half = Vec2(pr * 1.5, pr * 1.5);
    } else {
      cyl(o, Vec3(0, 0, ph + 0.12), 0.008, 0.12);
      box(o, Vec3(0.05, 0, ph + 0.24), Vec3(0.07, 0.04, 0.03), Material::Diffuse, rotY(0.3));
      o.half = Vec2(0.12, pr);
    }
  }
  return o;
}

} // namespace detail
} // namespace synth
} // namespace pcl_dgr
