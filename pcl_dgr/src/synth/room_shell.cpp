// The room shell: size and type, doors, windows and niches, then floor, walls with their holes,
// ceiling and skirting. Openings are not just holes: their reveals, window frames and the space
// behind a door are modelled, because a depth camera sees into them.
#include "room_builder.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace pcl_dgr {
namespace synth {
namespace detail {

namespace {

/// Planar quad with centre c and half-edge vectors u, v (any orientation; quads are two-sided).
Primitive quad(const Vec3& c, const Vec3& u, const Vec3& v)
{
  Primitive p;
  p.shape = Shape::Quad;
  p.center = c;
  p.half_size = Vec3(u.norm(), v.norm(), 0);
  Mat3 r;
  r.col(0) = u.normalized();
  r.col(1) = v.normalized();
  r.col(2) = r.col(0).cross(r.col(1));
  p.rotation = r;
  return p;
}

} // namespace

void RoomBuilder::chooseRoom()
{
  double total = 0;
  for (double w : P_.room_type_weights)
    total += std::max(0.0, w);
  double u = rng_.uniform() * (total > 0 ? total : 1.0);
  int type = 0;
  for (int k = 0; k < 4; ++k) {
    u -= std::max(0.0, P_.room_type_weights[k]);
    if (u < 0) {
      type = k;
      break;
    }
    type = k;
  }
  scene_.room_type = static_cast<RoomType>(type);
  W_ = rng_.uniform(P_.min_size.x(), P_.max_size.x());
  D_ = rng_.uniform(P_.min_size.y(), P_.max_size.y());
  H_ = rng_.uniform(P_.min_size.z(), P_.max_size.z());
  scene_.room_size = Vec3(W_, D_, H_);
  thickness_ = rng_.uniform(0.1, 0.25);
}

bool RoomBuilder::openingFree(int w, double s0, double s1, double z0, double z1) const
{
  for (const Opening& o : openings_)
    if (o.wall == w && s0 < o.s1 + 0.3 && s1 > o.s0 - 0.3 && z0 < o.z1 + 0.1 && z1 > o.z0 - 0.1)
      return false;
  return true;
}

void RoomBuilder::chooseOpenings()
{
  const int doors = rng_.uniformInt(P_.min_doors, std::max(P_.min_doors, P_.max_doors));
  const int windows = rng_.uniformInt(P_.min_windows, std::max(P_.min_windows, P_.max_windows));
  auto tryAdd = [&](Opening o, double width, double z0, double z1) {
    for (int attempt = 0; attempt < 30; ++attempt) {
      o.wall = rng_.uniformInt(0, 3);
      const double L = wall(o.wall).length;
      if (L < width + 0.5)
        continue;
      o.s0 = rng_.uniform(0.25, L - width - 0.25);
      o.s1 = o.s0 + width;
      o.z0 = z0;
      o.z1 = z1;
      if (openingFree(o.wall, o.s0, o.s1, o.z0, o.z1)) {
        openings_.push_back(o);
        return;
      }
    }
  };
  for (int i = 0; i < doors; ++i) {
    Opening o;
    o.kind = Opening::Door;
    o.depth = thickness_;
    tryAdd(o, rng_.uniform(0.78, 0.95), 0.0, std::min(H_ - 0.15, rng_.uniform(2.0, 2.12)));
  }
  for (int i = 0; i < windows; ++i) {
    Opening o;
    o.kind = Opening::Window;
    o.depth = thickness_;
    const double sill = rng_.uniform(0.75, 1.05);
    const double top = std::min(H_ - 0.2, sill + rng_.uniform(0.9, 1.5));
    tryAdd(o, rng_.uniform(0.6, 1.8), sill, top);
  }
  for (int i = 0; i < 2; ++i) {
    if (!rng_.bernoulli(P_.niche_probability))
      continue;
    Opening o;
    o.kind = Opening::Niche;
    o.depth = rng_.uniform(0.12, 0.45);
    const bool alcove = rng_.bernoulli(0.3);
    const double z0 = alcove ? 0.0 : rng_.uniform(0.8, 1.3);
    const double z1 = std::min(H_ - 0.2, z0 + (alcove ? rng_.uniform(1.8, 2.3) : rng_.uniform(0.35, 0.9)));
    tryAdd(o, rng_.uniform(0.4, 1.3), z0, z1);
  }
}

void RoomBuilder::addShell(Primitive p)
{
  p.object_id = -1;
  scene_.primitives.push_back(std::move(p));
}

void RoomBuilder::buildShell()
{
  const Vec3 ex(1, 0, 0), ey(0, 1, 0), ez(0, 0, 1);
  addShell(quad(Vec3(W_ / 2, D_ / 2, 0), ex * (W_ / 2), ey * (D_ / 2)));
  has_ceiling_ = rng_.bernoulli(P_.ceiling_probability);
  if (has_ceiling_)
    addShell(quad(Vec3(W_ / 2, D_ / 2, H_), ex * (W_ / 2), ey * (D_ / 2)));
  for (int w = 0; w < 4; ++w) {
    const Wall wl = wall(w);
    const double L = wl.length;
    // Local x = -t keeps the frame right-handed with local z = inward normal.
    Primitive p = quad(wallPoint(w, L / 2, H_ / 2, 0), -wallT(w) * (L / 2), ez * (H_ / 2));
    for (const Opening& o : openings_)
      if (o.wall == w) {
        Rect2 r;
        r.x0 = -(o.s1 - L / 2);
        r.x1 = -(o.s0 - L / 2);
        r.y0 = o.z0 - H_ / 2;
        r.y1 = o.z1 - H_ / 2;
        if (o.z0 <= 0)
          r.y0 = -H_ / 2 - 0.01; // doors reach the floor line
        p.holes.push_back(r);
      }
    addShell(p);
    skirting(w);
  }
  for (const Opening& o : openings_)
    openingGeometry(o);
}

void RoomBuilder::skirting(int w)
{
  if (!skirting_decided_) {
    has_skirting_ = rng_.bernoulli(0.7);
    skirting_h_ = rng_.uniform(0.06, 0.12);
    skirting_decided_ = true;
  }
  if (!has_skirting_)
    return;
  const double L = wall(w).length;
  std::vector<std::pair<double, double>> cuts;
  for (const Opening& o : openings_)
    if (o.wall == w && o.z0 <= 0.0)
      cuts.push_back({o.s0, o.s1});
  std::sort(cuts.begin(), cuts.end());
  double s = 0.0;
  auto piece = [&](double a, double b) {
    if (b - a < 0.05)
      return;
    Primitive p = makePrim(Shape::Box, wallPoint(w, 0.5 * (a + b), skirting_h_ / 2, 0.008),
                           Vec3((b - a) / 2, skirting_h_ / 2, 0.008), rotZ(std::atan2(wall(w).t.y(), wall(w).t.x())),
                           Material::Diffuse);
    addShell(p);
  };
  for (const auto& c : cuts) {
    piece(s, c.first);
    s = c.second;
  }
  piece(s, L);
}

void RoomBuilder::openingGeometry(const Opening& o)
{
  const Vec3 t = wallT(o.wall), n = wallN(o.wall), ez(0, 0, 1);
  const double d = o.depth;
  const double w = o.s1 - o.s0, h = o.z1 - o.z0;
  const double sm = 0.5 * (o.s0 + o.s1), zm = 0.5 * (o.z0 + o.z1);
  // Reveals: the faces of the hole through the wall, from the room (offset 0) to -d.
  addShell(quad(wallPoint(o.wall, o.s0, zm, -d / 2), n * (d / 2), ez * (h / 2)));
  addShell(quad(wallPoint(o.wall, o.s1, zm, -d / 2), n * (d / 2), ez * (h / 2)));
  addShell(quad(wallPoint(o.wall, sm, o.z1, -d / 2), n * (d / 2), t * (w / 2)));
  if (o.z0 > 0)
    addShell(quad(wallPoint(o.wall, sm, o.z0, -d / 2), n * (d / 2), t * (w / 2)));
  if (o.kind == Opening::Niche) {
    addShell(quad(wallPoint(o.wall, sm, zm, -d), t * (w / 2), ez * (h / 2)));
    return;
  }
  if (o.kind == Opening::Window) {
    // A frame with a mullion at the outer face; the glass itself returns no depth, and the
    // outside is beyond the sensor's range.
    const double fw = rng_.uniform(0.04, 0.07), off = -d + 0.04;
    const Mat3 r = rotZ(std::atan2(t.y(), t.x()));
    auto frameBar = [&](double s, double z, double hs, double hz) {
      addShell(makePrim(Shape::Box, wallPoint(o.wall, s, z, off), Vec3(hs, 0.025, hz), r, Material::Diffuse));
    };
    frameBar(o.s0 + fw / 2, zm, fw / 2, h / 2);
    frameBar(o.s1 - fw / 2, zm, fw / 2, h / 2);
    frameBar(sm, o.z0 + fw / 2, w / 2, fw / 2);
    frameBar(sm, o.z1 - fw / 2, w / 2, fw / 2);
    if (w > 0.9)
      frameBar(sm, zm, fw / 2, h / 2);
    if (rng_.bernoulli(0.5))
      frameBar(sm, o.z0 + h * rng_.uniform(0.55, 0.7), w / 2, fw / 2);
    // Inner sill board.
    if (rng_.bernoulli(0.7))
      addShell(makePrim(Shape::Box, wallPoint(o.wall, sm, o.z0 - 0.01, 0.02 - d / 2),
                        Vec3(w / 2 + 0.05, d / 2 + 0.04, 0.012), r, Material::Diffuse));
    return;
  }
  // Door: a corridor or next room behind it, and possibly an open door leaf.
  const double cw = w + rng_.uniform(0.6, 3.0), cd = rng_.uniform(1.0, 3.0), ch = std::min(H_, 2.6);
  const double cs = sm + rng_.uniform(-0.3, 0.3) * (cw - w);
  addShell(quad(wallPoint(o.wall, cs, 0, -d - cd / 2), t * (cw / 2), n * (cd / 2)));   // floor
  addShell(quad(wallPoint(o.wall, cs, ch / 2, -d - cd), t * (cw / 2), ez * (ch / 2))); // back wall
  addShell(quad(wallPoint(o.wall, cs - cw / 2, ch / 2, -d - cd / 2), n * (cd / 2), ez * (ch / 2)));
  addShell(quad(wallPoint(o.wall, cs + cw / 2, ch / 2, -d - cd / 2), n * (cd / 2), ez * (ch / 2)));
  addShell(quad(wallPoint(o.wall, cs, ch, -d - cd / 2), t * (cw / 2), n * (cd / 2))); // ceiling
  // Keep the space in front of the door clear of furniture.
  Footprint k;
  k.c = Vec2(wallPoint(o.wall, sm, 0, 0.55).x(), wallPoint(o.wall, sm, 0, 0.55).y());
  k.h = Vec2(w / 2 + 0.15, 0.55);
  k.yaw = std::atan2(t.y(), t.x());
  k.height = 10;
  keepouts_.push_back(k);
  const double u = rng_.uniform();
  if (u < 0.25) {
    // Closed door, slightly recessed.
    Obj leaf;
    boxMinMax(leaf, Vec3(-w / 2 + 0.005, -0.02, 0.0), Vec3(w / 2 - 0.005, 0.02, h - 0.005));
    commitShellObj(leaf, wallPoint(o.wall, sm, 0, -d / 2), std::atan2(t.y(), t.x()), false);
  } else if (u < 0.75) {
    // Open leaf hinged at one side, swung into the room (inside the keep-out zone).
    const bool left = rng_.bernoulli(0.5);
    const double ang = rng_.uniform(0.3, 1.6);
    const double sh = left ? o.s0 : o.s1;
    const Vec3 hinge = wallPoint(o.wall, sh, 0, -0.02);
    const double base = std::atan2(t.y(), t.x()) + (left ? 0.0 : kPi);
    const double yaw = base + (left ? ang : -ang);
    Obj leaf;
    boxMinMax(leaf, Vec3(0.0, -0.02, 0.0), Vec3(w - 0.01, 0.02, h - 0.01));
    box(leaf, Vec3(w - 0.08, -0.05, 1.0), Vec3(0.06, 0.012, 0.01)); // handle
    commitShellObj(leaf, hinge, yaw, true);
  }
}

void RoomBuilder::commitShellObj(const Obj& o, const Vec3& pos, double yaw, bool in_room)
{
  const Mat3 r = rotZ(yaw);
  const int id = in_room ? next_id_++ : -1;
  for (Primitive p : o.prims) {
    p.center = r * p.center + pos;
    p.rotation = r * p.rotation;
    p.object_id = id;
    scene_.primitives.push_back(p);
  }
}

} // namespace detail
} // namespace synth
} // namespace pcl_dgr
