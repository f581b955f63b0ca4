// Furniture built around a carcass with doors, drawers or shelves: kitchen counters (with sink,
// hob and wall cabinets), tall units and fridges, shelves with books, desks, TV units, cabinets.
#include "room_builder.h"

#include <algorithm>
#include <cmath>

namespace pcl_dgr {
namespace synth {
namespace detail {

void RoomBuilder::handleV(Obj& o, double x, double y, double z, double len)
{
  box(o, Vec3(x, y - 0.012, z), Vec3(0.007, 0.012, len / 2));
}

void RoomBuilder::handleH(Obj& o, double x, double y, double z, double len)
{
  box(o, Vec3(x, y - 0.012, z), Vec3(len / 2, 0.012, 0.007));
}

void RoomBuilder::fronts(Obj& o, double x0, double x1, double yf, double z0, double z1, double unit_w, double drawer_p,
                         bool handle_top)
{
  const int n = std::max(1, static_cast<int>(std::lround((x1 - x0) / unit_w)));
  const double uw = (x1 - x0) / n;
  for (int i = 0; i < n; ++i) {
    const double xa = x0 + i * uw, xb = xa + uw;
    if (rng_.bernoulli(drawer_p)) {
      const int k = rng_.uniformInt(2, 4);
      const double hh = (z1 - z0) / k;
      for (int j = 0; j < k; ++j) {
        const double za = z0 + j * hh, zb = za + hh;
        boxMinMax(o, Vec3(xa + 0.005, yf - 0.018, za + 0.005), Vec3(xb - 0.005, yf, zb - 0.005));
        handleH(o, 0.5 * (xa + xb), yf - 0.018, zb - std::min(0.05, hh * 0.3), std::min(0.15, uw * 0.5));
      }
    } else {
      boxMinMax(o, Vec3(xa + 0.005, yf - 0.018, z0 + 0.005), Vec3(xb - 0.005, yf, z1 - 0.005));
      const double hx = (i % 2 == 0) ? xb - 0.05 : xa + 0.05;
      const double hz = handle_top ? z1 - 0.1 : z0 + 0.1;
      handleV(o, hx, yf - 0.018, hz, 0.12);
    }
  }
}

Obj RoomBuilder::counter(double L, bool wall_cabinets)
{
  Obj o;
  const double D = 0.6, Hc = rng_.uniform(0.86, 0.92);
  o.half = Vec2(L / 2, D / 2);
  boxMinMax(o, Vec3(-L / 2, -D / 2 + 0.06, 0), Vec3(L / 2, D / 2, 0.1));         // plinth
  boxMinMax(o, Vec3(-L / 2, -D / 2 + 0.02, 0.1), Vec3(L / 2, D / 2, Hc - 0.04)); // carcass
  fronts(o, -L / 2, L / 2, -D / 2 + 0.02, 0.1, Hc - 0.04, rng_.uniform(0.4, 0.6), 0.3);
  boxMinMax(o, Vec3(-L / 2 - 0.005, -D / 2 - 0.02, Hc - 0.04), Vec3(L / 2 + 0.005, D / 2, Hc)); // worktop
  if (rng_.bernoulli(0.5))
    boxMinMax(o, Vec3(-L / 2, D / 2 - 0.015, Hc), Vec3(L / 2, D / 2, Hc + rng_.uniform(0.05, 0.12)));
  double free_x0 = -L / 2 + 0.03, free_x1 = L / 2 - 0.03;
  if (L > 1.1 && rng_.bernoulli(0.6)) {
    // Sink: a raised rim and a tap.
    const double sx = rng_.uniform(-L / 2 + 0.4, L / 2 - 0.4), sw = 0.25, sd = 0.2;
    for (int s = -1; s <= 1; s += 2) {
      boxMinMax(o, Vec3(sx + s * sw - 0.015, -sd, Hc), Vec3(sx + s * sw + 0.015, sd, Hc + 0.015));
      boxMinMax(o, Vec3(sx - sw, s * sd - 0.015, Hc), Vec3(sx + sw, s * sd + 0.015, Hc + 0.015));
    }
    cyl(o, Vec3(sx, sd + 0.06, Hc + 0.13), 0.015, 0.13);
    box(o, Vec3(sx, sd - 0.03, Hc + 0.25), Vec3(0.012, 0.09, 0.012));
    if (sx < 0)
      free_x0 = sx + sw + 0.05;
    else
      free_x1 = sx - sw - 0.05;
  }
  if (L > 1.2 && rng_.bernoulli(0.5)) {
    // Hob (glossy black: no depth) on the free side.
    const double hx = 0.5 * (free_x0 + free_x1);
    if (free_x1 - free_x0 > 0.7) {
      boxMinMax(o, Vec3(hx - 0.29, -0.25, Hc), Vec3(hx + 0.29, 0.25, Hc + 0.006), Material::Absorbing);
      if (wall_cabinets) {
        boxMinMax(o, Vec3(hx - 0.3, D / 2 - 0.5, 1.55), Vec3(hx + 0.3, D / 2, 1.65)); // hood
        boxMinMax(o, Vec3(hx - 0.12, D / 2 - 0.3, 1.65), Vec3(hx + 0.12, D / 2, 2.1));
      }
      if (hx - 0.35 - free_x0 > free_x1 - hx - 0.35)
        free_x1 = hx - 0.35;
      else
        free_x0 = hx + 0.35;
    }
  }
  o.height = Hc;
  const double clearance = wall_cabinets ? 1.45 - Hc - 0.05 : 0.8;
  if (free_x1 - free_x0 > 0.15) {
    Support s;
    s.top = Vec3(0.5 * (free_x0 + free_x1), -0.03, Hc);
    s.half = Vec2(0.5 * (free_x1 - free_x0), 0.24);
    s.clearance = clearance;
    o.supports.push_back(s);
  }
  if (wall_cabinets) {
    const double z0 = rng_.uniform(1.4, 1.55), z1 = std::min(H_ - 0.05, z0 + rng_.uniform(0.55, 0.8));
    const double wd = rng_.uniform(0.3, 0.38);
    boxMinMax(o, Vec3(-L / 2, D / 2 - wd + 0.02, z0), Vec3(L / 2, D / 2, z1));
    fronts(o, -L / 2, L / 2, D / 2 - wd + 0.02, z0, z1, rng_.uniform(0.4, 0.6), 0.0, false);
    o.height = z1;
  }
  return o;
}

Obj RoomBuilder::tallUnit(bool fridge)
{
  Obj o;
  const double w = fridge ? rng_.uniform(0.6, 0.75) : rng_.uniform(0.4, 0.9);
  const double d = fridge ? rng_.uniform(0.62, 0.7) : rng_.uniform(0.4, 0.62);
  const double h = std::min(H_ - 0.1, fridge ? rng_.uniform(1.7, 2.0) : rng_.uniform(1.6, 2.2));
  o.half = Vec2(w / 2, d / 2);
  o.height = h;
  boxMinMax(o, Vec3(-w / 2, -d / 2 + 0.03, 0.0), Vec3(w / 2, d / 2, h));
  if (fridge) {
    const double split = rng_.uniform(0.55, 0.8);
    boxMinMax(o, Vec3(-w / 2 + 0.005, -d / 2, 0.05), Vec3(w / 2 - 0.005, -d / 2 + 0.03, split - 0.01));
    boxMinMax(o, Vec3(-w / 2 + 0.005, -d / 2, split + 0.01), Vec3(w / 2 - 0.005, -d / 2 + 0.03, h - 0.01));
    handleV(o, w / 2 - 0.05, -d / 2, split - 0.2, 0.25);
    handleV(o, w / 2 - 0.05, -d / 2, split + 0.35, 0.45);
  } else {
    fronts(o, -w / 2, w / 2, -d / 2 + 0.03, 0.05, h - 0.02, rng_.uniform(0.4, 0.6), 0.2);
  }
  return o;
}

Obj RoomBuilder::shelf()
{
  Obj o;
  const double w = rng_.uniform(0.6, 1.2), d = rng_.uniform(0.25, 0.4);
  const double h = std::min(H_ - 0.1, rng_.uniform(0.8, 2.1)), t = rng_.uniform(0.016, 0.025);
  o.half = Vec2(w / 2, d / 2);
  o.height = h;
  boxMinMax(o, Vec3(-w / 2, -d / 2, 0), Vec3(-w / 2 + t, d / 2, h));
  boxMinMax(o, Vec3(w / 2 - t, -d / 2, 0), Vec3(w / 2, d / 2, h));
  boxMinMax(o, Vec3(-w / 2 + t, -d / 2, h - t), Vec3(w / 2 - t, d / 2, h));
  boxMinMax(o, Vec3(-w / 2 + t, -d / 2 + 0.01, 0), Vec3(w / 2 - t, d / 2, 0.06));
  boxMinMax(o, Vec3(-w / 2 + t, d / 2 - 0.006, 0.06), Vec3(w / 2 - t, d / 2, h - t));
  const int levels = std::max(1, static_cast<int>((h - 0.1) / rng_.uniform(0.28, 0.42)));
  const double sp = (h - 0.06 - t) / levels;
  for (int l = 0; l < levels; ++l) {
    const double zb = 0.06 + l * sp; // bottom of the level
    if (l > 0)
      boxMinMax(o, Vec3(-w / 2 + t, -d / 2 + 0.005, zb - t), Vec3(w / 2 - t, d / 2 - 0.006, zb));
    const double free_h = sp - t;
    const double u = rng_.uniform();
    if (u < 0.65) {
      // Books: a run of upright boxes of random width, height and depth.
      double x = -w / 2 + t + 0.003;
      const double xend = w / 2 - t - 0.003;
      while (x < xend - 0.015) {
        if (rng_.bernoulli(0.08)) {
          x += rng_.uniform(0.04, 0.2);
          continue;
        }
        const double bw = std::min(xend - x, rng_.uniform(0.015, 0.06));
        const double bh = std::min(free_h - 0.01, rng_.uniform(0.55, 0.95) * free_h);
        const double bd = rng_.uniform(0.6, 0.95) * (d - 0.01);
        if (bh > 0.05 && bw > 0.01)
          boxMinMax(o, Vec3(x, -d / 2 + 0.005 + rng_.uniform(0, 0.02), zb), Vec3(x + bw, -d / 2 + 0.005 + bd, zb + bh),
                    rng_.bernoulli(0.05) ? Material::Dark : Material::Diffuse);
        x += bw + rng_.uniform(0.0, 0.004);
      }
    } else if (u < 0.9) {
      Support s;
      s.top = Vec3(0, 0, zb);
      s.half = Vec2(w / 2 - t - 0.01, d / 2 - 0.02);
      s.clearance = free_h - 0.01;
      o.supports.push_back(s);
    }
  }
  if (h < 1.5) {
    Support s;
    s.top = Vec3(0, 0, h);
    s.half = Vec2(w / 2 - 0.02, d / 2 - 0.02);
    s.clearance = 0.6;
    o.supports.push_back(s);
  }
  return o;
}

Obj RoomBuilder::desk()
{
  Obj o;
  const double w = rng_.uniform(1.0, 1.7), d = rng_.uniform(0.6, 0.8), ht = rng_.uniform(0.72, 0.76);
  o.half = Vec2(w / 2, d / 2);
  o.height = ht;
  boxMinMax(o, Vec3(-w / 2, -d / 2, ht - 0.03), Vec3(w / 2, d / 2, ht));
  const bool pedestal = rng_.bernoulli(0.5);
  const double side = rng_.bernoulli(0.5) ? 1.0 : -1.0;
  if (rng_.bernoulli(0.5)) {
    for (int s = -1; s <= 1; s += 2)
      if (!(pedestal && s == side))
        boxMinMax(o, Vec3(s * w / 2 - (s > 0 ? 0.025 : 0.0), -d / 2 + 0.03, 0),
                  Vec3(s * w / 2 + (s < 0 ? 0.025 : 0.0), d / 2 - 0.03, ht - 0.03));
  } else {
    for (int sx = -1; sx <= 1; sx += 2)
      for (int sy = -1; sy <= 1; sy += 2)
        if (!(pedestal && sx == side))
          box(o, Vec3(sx * (w / 2 - 0.04), sy * (d / 2 - 0.04), (ht - 0.03) / 2), Vec3(0.02, 0.02, (ht - 0.03) / 2));
  }
  if (pedestal) {
    const double x0 = side > 0 ? w / 2 - 0.42 : -w / 2, x1 = x0 + 0.42;
    boxMinMax(o, Vec3(x0, -d / 2 + 0.04, 0.02), Vec3(x1, d / 2 - 0.02, ht - 0.03));
    fronts(o, x0, x1, -d / 2 + 0.04, 0.03, ht - 0.04, 0.42, 1.0);
  }
  if (rng_.bernoulli(0.5))
    boxMinMax(o, Vec3(-w / 2 + 0.05, d / 2 - 0.05, 0.3), Vec3(w / 2 - 0.05, d / 2 - 0.03, ht - 0.03));
  if (rng_.bernoulli(0.85)) {
    // Monitor facing -y: stand, neck, body, and a screen that returns no depth.
    const double mw = rng_.uniform(0.45, 0.65), mh = rng_.uniform(0.27, 0.38), mx = rng_.uniform(-0.15, 0.15);
    boxMinMax(o, Vec3(mx - 0.11, 0.05, ht), Vec3(mx + 0.11, 0.25, ht + 0.015));
    boxMinMax(o, Vec3(mx - 0.025, 0.17, ht), Vec3(mx + 0.025, 0.2, ht + 0.2));
    boxMinMax(o, Vec3(mx - mw / 2, 0.12, ht + 0.1), Vec3(mx + mw / 2, 0.165, ht + 0.1 + mh));
    boxMinMax(o, Vec3(mx - mw / 2 + 0.015, 0.115, ht + 0.115), Vec3(mx + mw / 2 - 0.015, 0.12, ht + 0.085 + mh),
              Material::Absorbing);
    boxMinMax(o, Vec3(mx - 0.22, -0.25, ht), Vec3(mx + 0.22, -0.11, ht + 0.02), Material::Dark); // keyboard
    ell(o, Vec3(mx + 0.32, -0.18, ht + 0.015), Vec3(0.03, 0.055, 0.018));                        // mouse
    if (w > 1.25) {
      Support s;
      const double xs = mx + mw / 2 + 0.1;
      s.top = Vec3(0.5 * (xs + w / 2 - 0.03), 0, ht);
      s.half = Vec2(0.5 * (w / 2 - 0.03 - xs), d / 2 - 0.04);
      s.clearance = 0.8;
      if (s.half.x() > 0.08)
        o.supports.push_back(s);
    }
  } else {
    Support s;
    s.top = Vec3(0, 0, ht);
    s.half = Vec2(w / 2 - 0.03, d / 2 - 0.03);
    s.clearance = 0.8;
    o.supports.push_back(s);
  }
  if (!pedestal && rng_.bernoulli(0.5)) {
    const double x = -side * (w / 2 - 0.2);
    boxMinMax(o, Vec3(x - 0.1, -0.1, 0.0), Vec3(x + 0.1, 0.32, 0.44),
              rng_.bernoulli(0.5) ? Material::Dark : Material::Diffuse);
  }
  return o;
}

Obj RoomBuilder::tvUnit()
{
  Obj o;
  const double w = rng_.uniform(1.1, 2.0), d = rng_.uniform(0.38, 0.5), h = rng_.uniform(0.4, 0.6);
  o.half = Vec2(w / 2, d / 2);
  boxMinMax(o, Vec3(-w / 2, -d / 2 + 0.02, 0.04), Vec3(w / 2, d / 2, h));
  fronts(o, -w / 2, w / 2, -d / 2 + 0.02, 0.05, h - 0.01, rng_.uniform(0.4, 0.7), 0.4);
  const double tw = rng_.uniform(0.8, 1.3), th = tw * 0.58;
  boxMinMax(o, Vec3(-0.15, -0.1, h), Vec3(0.15, 0.1, h + 0.02));
  boxMinMax(o, Vec3(-0.03, 0.0, h), Vec3(0.03, 0.04, h + 0.12));
  boxMinMax(o, Vec3(-tw / 2, 0.0, h + 0.08), Vec3(tw / 2, 0.05, h + 0.08 + th));
  boxMinMax(o, Vec3(-tw / 2 + 0.01, -0.004, h + 0.09), Vec3(tw / 2 - 0.01, 0.0, h + 0.07 + th), Material::Absorbing);
  o.height = h + 0.1 + th;
  if (w - tw > 0.4) {
    for (int s = -1; s <= 1; s += 2) {
      Support sp;
      sp.top = Vec3(s * (tw / 2 + (w - tw) / 4), 0, h);
      sp.half = Vec2((w - tw) / 4 - 0.03, d / 2 - 0.03);
      sp.clearance = 0.6;
      if (sp.half.x() > 0.06)
        o.supports.push_back(sp);
    }
  }
  return o;
}

Obj RoomBuilder::cabinet(double w, double d, double h, double drawer_p, bool top_support)
{
  Obj o;
  o.half = Vec2(w / 2, d / 2);
  o.height = h;
  boxMinMax(o, Vec3(-w / 2, -d / 2 + 0.04, 0), Vec3(w / 2, d / 2, 0.06));
  boxMinMax(o, Vec3(-w / 2, -d / 2 + 0.02, 0.06), Vec3(w / 2, d / 2, h - 0.025));
  boxMinMax(o, Vec3(-w / 2 - 0.01, -d / 2 - 0.01, h - 0.025), Vec3(w / 2 + 0.01, d / 2, h));
  fronts(o, -w / 2, w / 2, -d / 2 + 0.02, 0.07, h - 0.03, rng_.uniform(0.35, 0.6), drawer_p);
  if (top_support) {
    Support s;
    s.top = Vec3(0, -0.01, h);
    s.half = Vec2(w / 2 - 0.02, d / 2 - 0.03);
    s.clearance = 0.8;
    o.supports.push_back(s);
  }
  return o;
}

} // namespace detail
} // namespace synth
} // namespace pcl_dgr
