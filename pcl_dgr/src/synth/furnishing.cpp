// What goes into a room of each type (kitchen, office, living room, bedroom), then generic
// objects up to the room's object count, radiators, and the clutter on every support.
#include "room_builder.h"

#include <algorithm>
#include <cmath>

namespace pcl_dgr {
namespace synth {
namespace detail {

void RoomBuilder::furnish()
{
  const double area = W_ * D_;
  const int target =
      std::max(3, static_cast<int>(std::lround(area * 0.4 * P_.furniture_density * rng_.uniform(0.7, 1.3))));
  int placed = 0;
  auto count = [&](int id) {
    if (id >= 0)
      ++placed;
    return id;
  };
  // Rugs lie under furniture, so they are added without a footprint.
  if ((scene_.room_type == RoomType::Living || scene_.room_type == RoomType::Bedroom) && rng_.bernoulli(0.4)) {
    const double rw = rng_.uniform(1.2, std::min(2.5, W_ - 1.0)), rd = rng_.uniform(0.8, std::min(2.0, D_ - 1.0));
    if (rw > 1.0 && rd > 0.7) {
      Obj rug;
      boxMinMax(rug, Vec3(-rw / 2, -rd / 2, 0), Vec3(rw / 2, rd / 2, rng_.uniform(0.008, 0.02)));
      const Mat3 r = rotZ(randomYaw());
      const Vec3 c(rng_.uniform(rw / 2 + 0.3, W_ - rw / 2 - 0.3), rng_.uniform(rd / 2 + 0.3, D_ - rd / 2 - 0.3), 0);
      const int id = next_id_++;
      for (Primitive p : rug.prims) {
        p.center = r * p.center + c;
        p.rotation = r * p.rotation;
        p.object_id = id;
        scene_.primitives.push_back(p);
      }
    }
  }
  switch (scene_.room_type) {
  case RoomType::Kitchen: {
    const int runs = rng_.uniformInt(1, 2);
    for (int k = 0; k < runs; ++k) {
      const double L = rng_.uniform(1.2, std::min(3.6, std::max(W_, D_) - 0.3));
      int id = count(placeAgainstWall(counter(L, rng_.bernoulli(0.7)), 40, -1, true));
      if (id < 0)
        count(placeAgainstWall(counter(std::max(0.8, L * 0.6), false), 40, -1, true));
    }
    if (rng_.bernoulli(0.8))
      count(placeAgainstWall(tallUnit(true), 40));
    if (rng_.bernoulli(0.4))
      count(placeAgainstWall(tallUnit(false), 30));
    if (area > 12 && rng_.bernoulli(0.25)) {
      // Island: a counter standing free, with stools.
      Obj island = counter(rng_.uniform(1.0, 1.8), false);
      const int id = count(placeFree(island, 40, 0.8));
      if (id >= 0)
        for (int s = 0; s < rng_.uniformInt(0, 3); ++s)
          count(placeFree(stool(), 20, 0.15));
    }
    if (area > 9 && rng_.bernoulli(0.7)) {
      Obj t = table();
      const int id = count(placeFree(t, 40, 0.6));
      if (id >= 0)
        chairsAround(id, t, rng_.uniformInt(1, 4), false);
    }
    if (rng_.bernoulli(0.6))
      count(placeAgainstWall(bin(), 20));
    break;
  }
  case RoomType::Office: {
    const int desks = rng_.uniformInt(1, area > 15 ? 3 : 2);
    for (int k = 0; k < desks; ++k) {
      Obj d = desk();
      const int id = count(placeAgainstWall(d, 40));
      if (id >= 0 && rng_.bernoulli(0.85))
        chairsAround(id, d, 1, true);
    }
    for (int k = 0; k < rng_.uniformInt(1, 2); ++k)
      count(placeAgainstWall(shelf(), 30));
    for (int k = 0; k < rng_.uniformInt(0, 2); ++k)
      count(placeAgainstWall(cabinet(rng_.uniform(0.4, 0.5), 0.6, rng_.uniform(0.7, 1.3), 1.0, true), 30));
    if (area > 12 && rng_.bernoulli(0.4)) {
      Obj t = table();
      const int id = count(placeFree(t, 30, 0.6));
      if (id >= 0)
        chairsAround(id, t, rng_.uniformInt(1, 4), rng_.bernoulli(0.5));
    }
    if (rng_.bernoulli(0.7))
      count(placeFree(bin(), 20, 0.1));
    break;
  }
  case RoomType::Living: {
    count(placeAgainstWall(sofa(false), 40));
    for (int k = 0; k < rng_.uniformInt(0, 2); ++k)
      count(placeFree(sofa(true), 30, 0.4));
    count(placeFree(table(true), 30, 0.4));
    if (rng_.bernoulli(0.7))
      count(placeAgainstWall(tvUnit(), 40));
    for (int k = 0; k < rng_.uniformInt(0, 2); ++k)
      count(placeAgainstWall(shelf(), 30));
    if (rng_.bernoulli(0.5))
      count(placeFree(floorLamp(), 20, 0.2));
    if (rng_.bernoulli(0.4))
      count(placeAgainstWall(
          cabinet(rng_.uniform(0.8, 1.4), rng_.uniform(0.4, 0.5), rng_.uniform(0.75, 1.0), 0.6, true), 30));
    break;
  }
  case RoomType::Bedroom: {
    const int bid = count(placeAgainstWall(bed(), 60));
    if (bid >= 0) {
      // Nightstands next to the head of the bed.
      const Footprint bf = placed_.back();
      const Mat3 r = rotZ(bf.yaw);
      for (int s = -1; s <= 1; s += 2) {
        if (!rng_.bernoulli(0.7))
          continue;
        Obj n = cabinet(rng_.uniform(0.4, 0.55), rng_.uniform(0.35, 0.45), rng_.uniform(0.45, 0.6), 1.0, true);
        const Vec3 off = r * Vec3(s * (bf.h.x() + n.half.x() + 0.05), bf.h.y() - n.half.y() - 0.01, 0);
        Footprint f;
        f.c = bf.c + Vec2(off.x(), off.y());
        f.h = n.half;
        f.yaw = bf.yaw;
        if (footprintFits(f, -1, 0.01)) {
          // A bedside lamp on it.
          const double hz = n.height;
          const double lx = rng_.uniform(-0.05, 0.05);
          cyl(n, Vec3(lx, 0.05, hz + 0.015), 0.06, 0.015);
          cyl(n, Vec3(lx, 0.05, hz + 0.15), 0.008, 0.13);
          cyl(n, Vec3(lx, 0.05, hz + 0.3), rng_.uniform(0.09, 0.14), 0.08);
          n.supports.clear();
          commit(n, f.c, f.yaw);
          ++placed;
        }
      }
    }
    if (rng_.bernoulli(0.8))
      count(placeAgainstWall(cabinet(rng_.uniform(0.8, 2.0), rng_.uniform(0.55, 0.62),
                                     std::min(H_ - 0.1, rng_.uniform(1.9, 2.2)), 0.0, false),
                             40));
    if (rng_.bernoulli(0.5))
      count(placeAgainstWall(
          cabinet(rng_.uniform(0.8, 1.4), rng_.uniform(0.4, 0.5), rng_.uniform(0.75, 1.0), 1.0, true), 30));
    if (rng_.bernoulli(0.4)) {
      Obj d = desk();
      const int id = count(placeAgainstWall(d, 30));
      if (id >= 0)
        chairsAround(id, d, 1, false);
    }
    break;
  }
  }
  // Fill up to the target with generic objects.
  for (int attempt = 0; placed < target && attempt < 4 * target; ++attempt) {
    const double u = rng_.uniform();
    int id = -1;
    if (u < 0.2)
      id = placeAgainstWall(shelf(), 20);
    else if (u < 0.35)
      id = placeFree(plant(), 20, 0.2);
    else if (u < 0.47)
      id = placeFree(boxes(), 20, 0.2);
    else if (u < 0.57)
      id = placeAgainstWall(bin(), 20);
    else if (u < 0.67)
      id = placeAgainstWall(cabinet(rng_.uniform(0.5, 1.2), rng_.uniform(0.35, 0.6), rng_.uniform(0.5, 1.1), 0.5, true),
                            20);
    else if (u < 0.75)
      id = placeFree(floorLamp(), 20, 0.2);
    else if (u < 0.83)
      id = placeFree(stool(), 20, 0.2);
    else if (u < 0.9) {
      Obj t = table(rng_.bernoulli(0.5));
      id = placeFree(t, 20, 0.5);
    } else if (u < 0.95 && area > 12)
      id = placeFree(pillar(), 20, 0.8);
    else
      id = placeAgainstWall(tallUnit(false), 20);
    if (id >= 0)
      ++placed;
  }
  // Radiators below some windows.
  for (const Opening& op : openings_) {
    if (op.kind != Opening::Window || op.z0 < 0.65 || !rng_.bernoulli(0.5))
      continue;
    Obj r = radiator(std::min(op.s1 - op.s0, rng_.uniform(0.6, 1.2)));
    if (r.height > op.z0 - 0.05)
      continue;
    const Vec3 c = wallPoint(op.wall, 0.5 * (op.s0 + op.s1), 0, 0.1);
    Footprint f;
    f.c = Vec2(c.x(), c.y());
    f.h = r.half;
    f.yaw = yawFacingFrom(op.wall);
    if (footprintFits(f, -1, 0.02))
      commit(r, f.c, f.yaw);
  }
  for (const Support& s : supports_)
    clutter(s);
  floorClutter();
}

} // namespace detail
} // namespace synth
} // namespace pcl_dgr
