// Tables and what people sit or lie on: tables (round, rectangular, low), chairs, office chairs,
// stools, sofas and armchairs, beds.
#include "room_builder.h"

#include <algorithm>
#include <cmath>

namespace pcl_dgr {
namespace synth {
namespace detail {

Obj RoomBuilder::table(bool low)
{
  Obj o;
  const double ht = low ? rng_.uniform(0.38, 0.5) : rng_.uniform(0.71, 0.77);
  const double th = rng_.uniform(0.02, 0.045);
  if (!low && rng_.bernoulli(0.2)) {
    const double r = rng_.uniform(0.4, 0.6);
    o.half = Vec2(r, r);
    cyl(o, Vec3(0, 0, ht - th / 2), r, th / 2);
    cyl(o, Vec3(0, 0, (ht - th) / 2), rng_.uniform(0.03, 0.06), (ht - th) / 2);
    cyl(o, Vec3(0, 0, 0.015), rng_.uniform(0.2, 0.3), 0.015);
    Support s;
    s.top = Vec3(0, 0, ht);
    s.half = Vec2(r * 0.68, r * 0.68);
    s.clearance = 1.0;
    o.supports.push_back(s);
    o.height = ht;
    return o;
  }
  const double w = low ? rng_.uniform(0.7, 1.3) : rng_.uniform(0.8, 1.9);
  const double d = low ? rng_.uniform(0.45, 0.75) : rng_.uniform(0.6, 1.0);
  o.half = Vec2(w / 2, d / 2);
  o.height = ht;
  boxMinMax(o, Vec3(-w / 2, -d / 2, ht - th), Vec3(w / 2, d / 2, ht));
  const double inset = rng_.uniform(0.03, 0.09);
  const bool round_legs = rng_.bernoulli(0.4);
  const double ls = rng_.uniform(0.03, 0.07);
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2) {
      const Vec3 c(sx * (w / 2 - inset - ls / 2), sy * (d / 2 - inset - ls / 2), (ht - th) / 2);
      if (round_legs)
        cyl(o, c, ls / 2, (ht - th) / 2);
      else
        box(o, c, Vec3(ls / 2, ls / 2, (ht - th) / 2));
    }
  if (rng_.bernoulli(0.5)) {
    const double ah = rng_.uniform(0.05, 0.1);
    const double ax = w / 2 - inset - ls, ay = d / 2 - inset - ls;
    boxMinMax(o, Vec3(-ax, -ay, ht - th - ah), Vec3(ax, -ay + 0.02, ht - th));
    boxMinMax(o, Vec3(-ax, ay - 0.02, ht - th - ah), Vec3(ax, ay, ht - th));
    boxMinMax(o, Vec3(-ax, -ay, ht - th - ah), Vec3(-ax + 0.02, ay, ht - th));
    boxMinMax(o, Vec3(ax - 0.02, -ay, ht - th - ah), Vec3(ax, ay, ht - th));
  }
  if (low && rng_.bernoulli(0.5))
    boxMinMax(o, Vec3(-w / 2 + inset, -d / 2 + inset, 0.08), Vec3(w / 2 - inset, d / 2 - inset, 0.1)); // shelf
  Support s;
  s.top = Vec3(0, 0, ht);
  s.half = Vec2(w / 2 - 0.03, d / 2 - 0.03);
  s.clearance = 1.0;
  o.supports.push_back(s);
  return o;
}

Obj RoomBuilder::chair()
{
  Obj o;
  const double s = rng_.uniform(0.4, 0.48), hs = rng_.uniform(0.43, 0.47), st = rng_.uniform(0.025, 0.05);
  o.half = Vec2(s / 2, s / 2);
  boxMinMax(o, Vec3(-s / 2, -s / 2, hs - st), Vec3(s / 2, s / 2, hs));
  const double ls = rng_.uniform(0.025, 0.04);
  const bool round_legs = rng_.bernoulli(0.4);
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2) {
      const Vec3 c(sx * (s / 2 - ls), sy * (s / 2 - ls), (hs - st) / 2);
      if (round_legs)
        cyl(o, c, ls / 2, (hs - st) / 2);
      else
        box(o, c, Vec3(ls / 2, ls / 2, (hs - st) / 2));
    }
  const double bh = rng_.uniform(0.3, 0.5);
  if (rng_.bernoulli(0.5)) {
    boxMinMax(o, Vec3(-s / 2 + 0.01, s / 2 - 0.03, hs), Vec3(s / 2 - 0.01, s / 2, hs + bh));
  } else {
    for (int sx = -1; sx <= 1; sx += 2)
      boxMinMax(o, Vec3(sx * (s / 2 - ls) - ls / 2, s / 2 - ls * 1.5, hs),
                Vec3(sx * (s / 2 - ls) + ls / 2, s / 2 - ls / 2, hs + bh));
    boxMinMax(o, Vec3(-s / 2 + 0.01, s / 2 - ls * 1.5, hs + bh - 0.1), Vec3(s / 2 - 0.01, s / 2 - ls / 2, hs + bh));
  }
  o.height = hs + bh;
  return o;
}

Obj RoomBuilder::officeChair()
{
  Obj o;
  o.half = Vec2(0.33, 0.33);
  for (int k = 0; k < 5; ++k) {
    const double a = k * 2 * kPi / 5;
    box(o, Vec3(0.15 * std::cos(a), 0.15 * std::sin(a), 0.06), Vec3(0.15, 0.02, 0.015), Material::Dark, rotZ(a));
    ell(o, Vec3(0.3 * std::cos(a), 0.3 * std::sin(a), 0.025), Vec3(0.025, 0.025, 0.025), Material::Dark);
  }
  cyl(o, Vec3(0, 0, 0.25), 0.025, 0.18);
  const double hs = rng_.uniform(0.44, 0.52);
  boxMinMax(o, Vec3(-0.24, -0.24, hs - 0.08), Vec3(0.24, 0.24, hs));
  boxMinMax(o, Vec3(-0.22, 0.2, hs + 0.05), Vec3(0.22, 0.26, hs + rng_.uniform(0.4, 0.6)));
  boxMinMax(o, Vec3(-0.05, 0.22, hs - 0.05), Vec3(0.05, 0.25, hs + 0.1));
  if (rng_.bernoulli(0.5))
    for (int sx = -1; sx <= 1; sx += 2)
      boxMinMax(o, Vec3(sx * 0.26 - 0.025, -0.12, hs + 0.18), Vec3(sx * 0.26 + 0.025, 0.16, hs + 0.21));
  o.height = hs + 0.6;
  return o;
}

Obj RoomBuilder::stool()
{
  Obj o;
  const double r = rng_.uniform(0.14, 0.2), h = rng_.uniform(0.45, 0.78);
  cyl(o, Vec3(0, 0, h - 0.02), r, 0.02);
  const int legs = rng_.uniformInt(3, 4);
  for (int k = 0; k < legs; ++k) {
    const double a = k * 2 * kPi / legs;
    cyl(o, Vec3((r - 0.03) * std::cos(a), (r - 0.03) * std::sin(a), (h - 0.04) / 2), 0.012, (h - 0.04) / 2);
  }
  o.half = Vec2(r, r);
  o.height = h;
  return o;
}

Obj RoomBuilder::sofa(bool armchair)
{
  Obj o;
  const double w = armchair ? rng_.uniform(0.75, 1.0) : rng_.uniform(1.5, 2.4), d = rng_.uniform(0.8, 1.0);
  const double aw = rng_.uniform(0.1, 0.25), seat = rng_.uniform(0.4, 0.46), back = rng_.uniform(0.75, 0.95);
  const double bt = rng_.uniform(0.15, 0.25), arm_h = rng_.uniform(0.55, 0.68);
  o.half = Vec2(w / 2, d / 2);
  o.height = back;
  double z0 = 0.0;
  if (rng_.bernoulli(0.6)) {
    z0 = rng_.uniform(0.06, 0.14);
    for (int sx = -1; sx <= 1; sx += 2)
      for (int sy = -1; sy <= 1; sy += 2)
        cyl(o, Vec3(sx * (w / 2 - 0.06), sy * (d / 2 - 0.06), z0 / 2), 0.02, z0 / 2);
  }
  const double base_top = seat - 0.14;
  boxMinMax(o, Vec3(-w / 2, -d / 2 + 0.02, z0), Vec3(w / 2, d / 2, base_top));
  boxMinMax(o, Vec3(-w / 2, d / 2 - bt, base_top), Vec3(w / 2, d / 2, back));
  for (int s = -1; s <= 1; s += 2)
    boxMinMax(o, Vec3(s > 0 ? w / 2 - aw : -w / 2, -d / 2, z0), Vec3(s > 0 ? w / 2 : -w / 2 + aw, d / 2 - bt, arm_h));
  const int n = armchair ? 1 : rng_.uniformInt(2, 3);
  const double iw = (w - 2 * aw) / n;
  for (int i = 0; i < n; ++i) {
    const double xa = -w / 2 + aw + i * iw;
    boxMinMax(o, Vec3(xa + 0.005, -d / 2 + 0.01, base_top), Vec3(xa + iw - 0.005, d / 2 - bt, seat));
    if (rng_.bernoulli(0.6))
      boxMinMax(o, Vec3(xa + 0.01, d / 2 - bt - 0.14, seat), Vec3(xa + iw - 0.01, d / 2 - bt, back - 0.05));
  }
  const int pillows = rng_.uniformInt(0, armchair ? 1 : 2);
  for (int k = 0; k < pillows; ++k) {
    const double sx = (k == 0 ? -1.0 : 1.0) * (w / 2 - aw - 0.2);
    ell(o, Vec3(sx, d / 2 - bt - 0.2, seat + 0.17), Vec3(0.18, 0.07, 0.17), Material::Diffuse, rotX(-0.3));
  }
  return o;
}

Obj RoomBuilder::bed()
{
  Obj o;
  const double widths[5] = {0.9, 1.2, 1.4, 1.6, 1.8};
  const double w = widths[rng_.uniformInt(0, 4)] + 0.06, l = rng_.uniform(2.0, 2.15);
  const double fh = rng_.uniform(0.2, 0.35), mh = rng_.uniform(0.16, 0.25);
  o.half = Vec2(w / 2, l / 2);
  double z0 = 0;
  if (rng_.bernoulli(0.6)) {
    z0 = rng_.uniform(0.06, 0.15);
    for (int sx = -1; sx <= 1; sx += 2)
      for (int sy = -1; sy <= 1; sy += 2)
        box(o, Vec3(sx * (w / 2 - 0.05), sy * (l / 2 - 0.05), z0 / 2), Vec3(0.03, 0.03, z0 / 2));
  }
  boxMinMax(o, Vec3(-w / 2, -l / 2, z0), Vec3(w / 2, l / 2 - 0.06, fh));
  boxMinMax(o, Vec3(-w / 2 + 0.02, -l / 2 + 0.02, fh), Vec3(w / 2 - 0.02, l / 2 - 0.08, fh + mh));
  boxMinMax(o, Vec3(-w / 2, l / 2 - 0.06, 0), Vec3(w / 2, l / 2, fh + mh + rng_.uniform(0.35, 0.7)));
  const double top = fh + mh;
  boxMinMax(o, Vec3(-w / 2 - 0.01, -l / 2 - 0.01, top - 0.15), Vec3(w / 2 + 0.01, l / 2 - 0.55, top + 0.05));
  const int pillows = w > 1.3 ? 2 : 1;
  for (int k = 0; k < pillows; ++k) {
    const double x = pillows == 1 ? 0.0 : (k == 0 ? -1 : 1) * w / 4;
    ell(o, Vec3(x, l / 2 - 0.32, top + 0.06), Vec3(std::min(0.32, w / 4 - 0.02 + 0.1 * (pillows == 1)), 0.2, 0.07));
  }
  o.height = top + 0.7;
  return o;
}

} // namespace detail
} // namespace synth
} // namespace pcl_dgr
