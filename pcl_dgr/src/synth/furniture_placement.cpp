// Putting objects on the floor: rejection sampling of oriented footprints, either with the back
// against a wall or free-standing, and chairs around a table.
#include "room_builder.h"

#include <cmath>

namespace pcl_dgr {
namespace synth {
namespace detail {

bool overlaps(const Footprint& a, const Footprint& b, double margin)
{
  const Vec2 ax[2] = {Vec2(std::cos(a.yaw), std::sin(a.yaw)), Vec2(-std::sin(a.yaw), std::cos(a.yaw))};
  const Vec2 bx[2] = {Vec2(std::cos(b.yaw), std::sin(b.yaw)), Vec2(-std::sin(b.yaw), std::cos(b.yaw))};
  const Vec2 d = b.c - a.c;
  const Vec2* axes[4] = {&ax[0], &ax[1], &bx[0], &bx[1]};
  for (const Vec2* n : axes) {
    const double ra = (a.h.x() + margin) * std::abs(n->dot(ax[0])) + (a.h.y() + margin) * std::abs(n->dot(ax[1]));
    const double rb = b.h.x() * std::abs(n->dot(bx[0])) + b.h.y() * std::abs(n->dot(bx[1]));
    if (std::abs(d.dot(*n)) > ra + rb)
      return false;
  }
  return true;
}

bool RoomBuilder::footprintFits(const Footprint& f, int ignore_id, double margin) const
{
  const Vec2 ax(std::cos(f.yaw), std::sin(f.yaw)), ay(-std::sin(f.yaw), std::cos(f.yaw));
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2) {
      const Vec2 q = f.c + ax * (sx * f.h.x()) + ay * (sy * f.h.y());
      if (q.x() < 0.005 || q.y() < 0.005 || q.x() > W_ - 0.005 || q.y() > D_ - 0.005)
        return false;
    }
  for (const Footprint& k : keepouts_)
    if (overlaps(f, k, 0.0))
      return false;
  for (const Footprint& p : placed_)
    if (p.id != ignore_id && overlaps(f, p, margin))
      return false;
  return true;
}

int RoomBuilder::commit(Obj o, const Vec2& pos, double yaw)
{
  const Mat3 r = rotZ(yaw);
  const Vec3 p3(pos.x(), pos.y(), 0);
  const int id = next_id_++;
  const bool dark = rng_.bernoulli(P_.dark_probability);
  for (Primitive p : o.prims) {
    p.center = r * p.center + p3;
    p.rotation = r * p.rotation;
    p.object_id = id;
    if (dark && p.material == Material::Diffuse)
      p.material = Material::Dark;
    scene_.primitives.push_back(p);
  }
  for (Support s : o.supports) {
    s.top = r * s.top + p3;
    s.yaw += yaw;
    supports_.push_back(s);
  }
  Footprint f;
  f.c = pos;
  f.h = o.half;
  f.yaw = yaw;
  f.height = o.height;
  f.id = id;
  placed_.push_back(f);
  return id;
}

int RoomBuilder::placeAgainstWall(const Obj& o, int tries, int wall_only, bool prefer_corner)
{
  for (int k = 0; k < tries; ++k) {
    const int w = wall_only >= 0 ? wall_only : rng_.uniformInt(0, 3);
    const double L = wall(w).length;
    if (L < 2 * o.half.x() + 0.04)
      continue;
    double s = rng_.uniform(o.half.x() + 0.02, L - o.half.x() - 0.02);
    if (prefer_corner && rng_.bernoulli(0.6))
      s = rng_.bernoulli(0.5) ? o.half.x() + 0.02 : L - o.half.x() - 0.02;
    bool ok = true;
    for (const Opening& op : openings_) {
      if (op.wall != w)
        continue;
      const bool overlap_s = s - o.half.x() < op.s1 + 0.05 && s + o.half.x() > op.s0 - 0.05;
      if (!overlap_s)
        continue;
      if (op.kind == Opening::Door || o.height > op.z0 - 0.02) {
        ok = false;
        break;
      }
    }
    if (!ok)
      continue;
    const double gap = rng_.uniform(0.02, 0.05);
    const Vec3 c = wallPoint(w, s, 0, o.half.y() + gap);
    Footprint f;
    f.c = Vec2(c.x(), c.y());
    f.h = o.half;
    f.yaw = yawFacingFrom(w);
    if (!footprintFits(f, -1, 0.03))
      continue;
    return commit(o, f.c, f.yaw);
  }
  return -1;
}

double RoomBuilder::randomYaw()
{
  if (rng_.bernoulli(P_.axis_aligned_probability))
    return rng_.uniformInt(0, 3) * kPi / 2 + rng_.uniform(-0.05, 0.05);
  return rng_.uniform(0, 2 * kPi);
}

int RoomBuilder::placeFree(const Obj& o, int tries, double margin)
{
  for (int k = 0; k < tries; ++k) {
    Footprint f;
    f.h = o.half;
    f.yaw = randomYaw();
    f.c = Vec2(rng_.uniform(0.1, W_ - 0.1), rng_.uniform(0.1, D_ - 0.1));
    if (!footprintFits(f, -1, margin))
      continue;
    return commit(o, f.c, f.yaw);
  }
  return -1;
}

void RoomBuilder::chairsAround(int table_id, const Obj& t, int count, bool office)
{
  const Footprint* tf = nullptr;
  for (const Footprint& f : placed_)
    if (f.id == table_id)
      tf = &f;
  if (!tf)
    return;
  const Footprint table_fp = *tf;
  const Mat3 r = rotZ(table_fp.yaw);
  for (int k = 0; k < count; ++k) {
    const int side = rng_.uniformInt(0, 3);
    Vec2 local;
    double yaw_local;
    const double push = rng_.uniform(-0.15, 0.15);
    switch (side) {
    case 0:
      local = Vec2(rng_.uniform(-0.6, 0.6) * t.half.x(), -t.half.y() - 0.18 - push);
      yaw_local = kPi;
      break;
    case 1:
      local = Vec2(rng_.uniform(-0.6, 0.6) * t.half.x(), t.half.y() + 0.18 + push);
      yaw_local = 0;
      break;
    case 2:
      local = Vec2(t.half.x() + 0.18 + push, rng_.uniform(-0.5, 0.5) * t.half.y());
      yaw_local = -kPi / 2;
      break;
    default:
      local = Vec2(-t.half.x() - 0.18 - push, rng_.uniform(-0.5, 0.5) * t.half.y());
      yaw_local = kPi / 2;
      break;
    }
    const Vec3 w3 = r * Vec3(local.x(), local.y(), 0);
    Obj c = office ? officeChair() : chair();
    Footprint f;
    f.c = table_fp.c + Vec2(w3.x(), w3.y());
    f.h = c.half;
    f.yaw = table_fp.yaw + yaw_local + rng_.uniform(-0.25, 0.25);
    if (!footprintFits(f, table_id, 0.05))
      continue;
    commit(c, f.c, f.yaw);
    placed_.back().id = table_id; // later chairs may also reach under the same table
  }
}

} // namespace detail
} // namespace synth
} // namespace pcl_dgr
