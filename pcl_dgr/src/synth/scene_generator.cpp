// Random indoor rooms built from primitives.
//
// Each object is assembled in its own local frame (x: width, y: depth with the back at +y, z up,
// footprint centred on the origin) and then placed on the floor with a yaw. Placement is
// rejection sampling on 2D oriented footprints (separating-axis test), which keeps objects from
// interpenetrating without any CSG. Objects that stand against a wall never cover a door and
// only stand below a window's sill.
#include <pcl_dgr/synth/random.h>
#include <pcl_dgr/synth/scene_generator.h>

#include <algorithm>
#include <cmath>

namespace pcl_dgr {
namespace synth {

namespace {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
constexpr double kPi = 3.14159265358979323846;

Mat3 rotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }
Mat3 rotX(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 rotY(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }

/// 2D oriented footprint of a placed object (or of a zone that must stay clear).
struct Footprint {
  Vec2 c = Vec2::Zero();
  Vec2 h = Vec2::Zero();
  double yaw = 0;
  double height = 0;
  int id = -1;
};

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

/// A horizontal surface that can carry clutter: top centre, half extents, yaw, free height.
struct Support {
  Vec3 top = Vec3::Zero();
  Vec2 half = Vec2::Zero();
  double yaw = 0;
  double clearance = 0.5;
};

/// An object under construction, in its local frame.
struct Obj {
  std::vector<Primitive> prims;
  std::vector<Support> supports;
  Vec2 half = Vec2::Zero(); ///< footprint half extents
  double height = 0;
};

Primitive makePrim(Shape s, const Vec3& c, const Vec3& h, const Mat3& r, Material m)
{
  Primitive p;
  p.shape = s;
  p.center = c;
  p.half_size = h;
  p.rotation = r;
  p.material = m;
  return p;
}

void box(Obj& o, const Vec3& c, const Vec3& h, Material m = Material::Diffuse, const Mat3& r = Mat3::Identity())
{
  o.prims.push_back(makePrim(Shape::Box, c, h, r, m));
}
void cyl(Obj& o, const Vec3& c, double radius, double half_h, Material m = Material::Diffuse,
         const Mat3& r = Mat3::Identity())
{
  o.prims.push_back(makePrim(Shape::Cylinder, c, Vec3(radius, radius, half_h), r, m));
}
void ell(Obj& o, const Vec3& c, const Vec3& radii, Material m = Material::Diffuse, const Mat3& r = Mat3::Identity())
{
  o.prims.push_back(makePrim(Shape::Ellipsoid, c, radii, r, m));
}
/// Box given by its min/max corners (axis-aligned in the object frame).
void boxMinMax(Obj& o, const Vec3& lo, const Vec3& hi, Material m = Material::Diffuse)
{
  box(o, 0.5 * (lo + hi), 0.5 * (hi - lo), m);
}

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

struct Opening {
  enum Kind { Door, Window, Niche } kind = Door;
  int wall = 0;
  double s0 = 0, s1 = 0, z0 = 0, z1 = 0;
  double depth = 0.15;
};

class RoomBuilder {
public:
  RoomBuilder(const SceneParams& p, Rng& rng, Scene& scene) : P_(p), rng_(rng), scene_(scene) {}

  void build()
  {
    chooseRoom();
    chooseOpenings();
    buildShell();
    furnish();
    wallDecor();
    ceilingLights();
    scene_.num_objects = next_id_;
  }

private:
  // ------------------------------------------------------------------ room shell
  struct Wall {
    Vec2 start, t, n;
    double length;
  };

  Wall wall(int w) const
  {
    switch (w) {
    case 0: return {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1), W_};
    case 1: return {Vec2(W_, 0), Vec2(0, 1), Vec2(-1, 0), D_};
    case 2: return {Vec2(W_, D_), Vec2(-1, 0), Vec2(0, -1), W_};
    default: return {Vec2(0, D_), Vec2(0, -1), Vec2(1, 0), D_};
    }
  }
  Vec3 wallPoint(int w, double s, double z, double offset) const
  {
    const Wall wl = wall(w);
    const Vec2 p = wl.start + wl.t * s + wl.n * offset;
    return Vec3(p.x(), p.y(), z);
  }
  Vec3 wallT(int w) const { const Wall wl = wall(w); return Vec3(wl.t.x(), wl.t.y(), 0); }
  Vec3 wallN(int w) const { const Wall wl = wall(w); return Vec3(wl.n.x(), wl.n.y(), 0); }
  /// Yaw that turns an object's back (+y) towards wall w.
  double yawFacingFrom(int w) const { const Vec2 n = wall(w).n; return std::atan2(n.x(), -n.y()); }

  void chooseRoom()
  {
    double total = 0;
    for (double w : P_.room_type_weights) total += std::max(0.0, w);
    double u = rng_.uniform() * (total > 0 ? total : 1.0);
    int type = 0;
    for (int k = 0; k < 4; ++k) {
      u -= std::max(0.0, P_.room_type_weights[k]);
      if (u < 0) { type = k; break; }
      type = k;
    }
    scene_.room_type = static_cast<RoomType>(type);
    W_ = rng_.uniform(P_.min_size.x(), P_.max_size.x());
    D_ = rng_.uniform(P_.min_size.y(), P_.max_size.y());
    H_ = rng_.uniform(P_.min_size.z(), P_.max_size.z());
    scene_.room_size = Vec3(W_, D_, H_);
    thickness_ = rng_.uniform(0.1, 0.25);
  }

  bool openingFree(int w, double s0, double s1, double z0, double z1) const
  {
    for (const Opening& o : openings_)
      if (o.wall == w && s0 < o.s1 + 0.3 && s1 > o.s0 - 0.3 && z0 < o.z1 + 0.1 && z1 > o.z0 - 0.1)
        return false;
    return true;
  }

  void chooseOpenings()
  {
    const int doors = rng_.uniformInt(P_.min_doors, std::max(P_.min_doors, P_.max_doors));
    const int windows = rng_.uniformInt(P_.min_windows, std::max(P_.min_windows, P_.max_windows));
    auto tryAdd = [&](Opening o, double width, double z0, double z1) {
      for (int attempt = 0; attempt < 30; ++attempt) {
        o.wall = rng_.uniformInt(0, 3);
        const double L = wall(o.wall).length;
        if (L < width + 0.5) continue;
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
      if (!rng_.bernoulli(P_.niche_probability)) continue;
      Opening o;
      o.kind = Opening::Niche;
      o.depth = rng_.uniform(0.12, 0.45);
      const bool alcove = rng_.bernoulli(0.3);
      const double z0 = alcove ? 0.0 : rng_.uniform(0.8, 1.3);
      const double z1 = std::min(H_ - 0.2, z0 + (alcove ? rng_.uniform(1.8, 2.3) : rng_.uniform(0.35, 0.9)));
      tryAdd(o, rng_.uniform(0.4, 1.3), z0, z1);
    }
  }

  void addShell(Primitive p)
  {
    p.object_id = -1;
    scene_.primitives.push_back(std::move(p));
  }

  void buildShell()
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
          if (o.z0 <= 0) r.y0 = -H_ / 2 - 0.01; // doors reach the floor line
          p.holes.push_back(r);
        }
      addShell(p);
      skirting(w);
    }
    for (const Opening& o : openings_)
      openingGeometry(o);
  }

  void skirting(int w)
  {
    if (!skirting_decided_) {
      has_skirting_ = rng_.bernoulli(0.7);
      skirting_h_ = rng_.uniform(0.06, 0.12);
      skirting_decided_ = true;
    }
    if (!has_skirting_) return;
    const double L = wall(w).length;
    std::vector<std::pair<double, double>> cuts;
    for (const Opening& o : openings_)
      if (o.wall == w && o.z0 <= 0.0) cuts.push_back({o.s0, o.s1});
    std::sort(cuts.begin(), cuts.end());
    double s = 0.0;
    auto piece = [&](double a, double b) {
      if (b - a < 0.05) return;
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

  void openingGeometry(const Opening& o)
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
      if (w > 0.9) frameBar(sm, zm, fw / 2, h / 2);
      if (rng_.bernoulli(0.5)) frameBar(sm, o.z0 + h * rng_.uniform(0.55, 0.7), w / 2, fw / 2);
      // Inner sill board.
      if (rng_.bernoulli(0.7))
        addShell(makePrim(Shape::Box, wallPoint(o.wall, sm, o.z0 - 0.01, 0.02 - d / 2),
                          Vec3(w / 2 + 0.05, d / 2 + 0.04, 0.012), r, Material::Diffuse));
      return;
    }
    // Door: a corridor or next room behind it, and possibly an open door leaf.
    const double cw = w + rng_.uniform(0.6, 3.0), cd = rng_.uniform(1.0, 3.0), ch = std::min(H_, 2.6);
    const double cs = sm + rng_.uniform(-0.3, 0.3) * (cw - w);
    addShell(quad(wallPoint(o.wall, cs, 0, -d - cd / 2), t * (cw / 2), n * (cd / 2)));       // floor
    addShell(quad(wallPoint(o.wall, cs, ch / 2, -d - cd), t * (cw / 2), ez * (ch / 2)));     // back wall
    addShell(quad(wallPoint(o.wall, cs - cw / 2, ch / 2, -d - cd / 2), n * (cd / 2), ez * (ch / 2)));
    addShell(quad(wallPoint(o.wall, cs + cw / 2, ch / 2, -d - cd / 2), n * (cd / 2), ez * (ch / 2)));
    addShell(quad(wallPoint(o.wall, cs, ch, -d - cd / 2), t * (cw / 2), n * (cd / 2)));      // ceiling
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

  /// Places an object at a 3D position without a footprint check (door leaves). A closed leaf
  /// belongs to the wall (id -1); an open one stands in the room and must be avoided by the camera.
  void commitShellObj(const Obj& o, const Vec3& pos, double yaw, bool in_room)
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

  // ------------------------------------------------------------------ placement
  bool footprintFits(const Footprint& f, int ignore_id, double margin) const
  {
    const Vec2 ax(std::cos(f.yaw), std::sin(f.yaw)), ay(-std::sin(f.yaw), std::cos(f.yaw));
    for (int sx = -1; sx <= 1; sx += 2)
      for (int sy = -1; sy <= 1; sy += 2) {
        const Vec2 q = f.c + ax * (sx * f.h.x()) + ay * (sy * f.h.y());
        if (q.x() < 0.005 || q.y() < 0.005 || q.x() > W_ - 0.005 || q.y() > D_ - 0.005)
          return false;
      }
    for (const Footprint& k : keepouts_)
      if (overlaps(f, k, 0.0)) return false;
    for (const Footprint& p : placed_)
      if (p.id != ignore_id && overlaps(f, p, margin)) return false;
    return true;
  }

  /// Moves the object into the world and records its footprint and supports.
  int commit(Obj o, const Vec2& pos, double yaw)
  {
    const Mat3 r = rotZ(yaw);
    const Vec3 p3(pos.x(), pos.y(), 0);
    const int id = next_id_++;
    const bool dark = rng_.bernoulli(P_.dark_probability);
    for (Primitive p : o.prims) {
      p.center = r * p.center + p3;
      p.rotation = r * p.rotation;
      p.object_id = id;
      if (dark && p.material == Material::Diffuse) p.material = Material::Dark;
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

  /// Against a wall (back to the wall). Returns the object id or -1.
  int placeAgainstWall(const Obj& o, int tries, int wall_only = -1, bool prefer_corner = false)
  {
    for (int k = 0; k < tries; ++k) {
      const int w = wall_only >= 0 ? wall_only : rng_.uniformInt(0, 3);
      const double L = wall(w).length;
      if (L < 2 * o.half.x() + 0.04) continue;
      double s = rng_.uniform(o.half.x() + 0.02, L - o.half.x() - 0.02);
      if (prefer_corner && rng_.bernoulli(0.6))
        s = rng_.bernoulli(0.5) ? o.half.x() + 0.02 : L - o.half.x() - 0.02;
      bool ok = true;
      for (const Opening& op : openings_) {
        if (op.wall != w) continue;
        const bool overlap_s = s - o.half.x() < op.s1 + 0.05 && s + o.half.x() > op.s0 - 0.05;
        if (!overlap_s) continue;
        if (op.kind == Opening::Door || o.height > op.z0 - 0.02) { ok = false; break; }
      }
      if (!ok) continue;
      const double gap = rng_.uniform(0.02, 0.05);
      const Vec3 c = wallPoint(w, s, 0, o.half.y() + gap);
      Footprint f;
      f.c = Vec2(c.x(), c.y());
      f.h = o.half;
      f.yaw = yawFacingFrom(w);
      if (!footprintFits(f, -1, 0.03)) continue;
      return commit(o, f.c, f.yaw);
    }
    return -1;
  }

  double randomYaw()
  {
    if (rng_.bernoulli(P_.axis_aligned_probability))
      return rng_.uniformInt(0, 3) * kPi / 2 + rng_.uniform(-0.05, 0.05);
    return rng_.uniform(0, 2 * kPi);
  }

  /// Free-standing, with random position and yaw. Returns the object id or -1.
  int placeFree(const Obj& o, int tries, double margin = 0.25)
  {
    for (int k = 0; k < tries; ++k) {
      Footprint f;
      f.h = o.half;
      f.yaw = randomYaw();
      f.c = Vec2(rng_.uniform(0.1, W_ - 0.1), rng_.uniform(0.1, D_ - 0.1));
      if (!footprintFits(f, -1, margin)) continue;
      return commit(o, f.c, f.yaw);
    }
    return -1;
  }

  // ------------------------------------------------------------------ furniture builders
  Material mat() { return Material::Diffuse; }

  void handleV(Obj& o, double x, double y, double z, double len)
  {
    box(o, Vec3(x, y - 0.012, z), Vec3(0.007, 0.012, len / 2));
  }
  void handleH(Obj& o, double x, double y, double z, double len)
  {
    box(o, Vec3(x, y - 0.012, z), Vec3(len / 2, 0.012, 0.007));
  }

  /// Fronts (doors or drawer stacks) over the front face y = yf of a carcass from z0 to z1.
  void fronts(Obj& o, double x0, double x1, double yf, double z0, double z1, double unit_w, double drawer_p,
              bool handle_top = true)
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

  Obj counter(double L, bool wall_cabinets)
  {
    Obj o;
    const double D = 0.6, Hc = rng_.uniform(0.86, 0.92);
    o.half = Vec2(L / 2, D / 2);
    boxMinMax(o, Vec3(-L / 2, -D / 2 + 0.06, 0), Vec3(L / 2, D / 2, 0.1));               // plinth
    boxMinMax(o, Vec3(-L / 2, -D / 2 + 0.02, 0.1), Vec3(L / 2, D / 2, Hc - 0.04));        // carcass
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
      if (sx < 0) free_x0 = sx + sw + 0.05; else free_x1 = sx - sw - 0.05;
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
        if (hx - 0.35 - free_x0 > free_x1 - hx - 0.35) free_x1 = hx - 0.35; else free_x0 = hx + 0.35;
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

  Obj tallUnit(bool fridge)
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

  Obj table(bool low = false)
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
        if (round_legs) cyl(o, c, ls / 2, (ht - th) / 2);
        else box(o, c, Vec3(ls / 2, ls / 2, (ht - th) / 2));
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

  Obj chair()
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
        if (round_legs) cyl(o, c, ls / 2, (hs - st) / 2);
        else box(o, c, Vec3(ls / 2, ls / 2, (hs - st) / 2));
      }
    const double bh = rng_.uniform(0.3, 0.5);
    if (rng_.bernoulli(0.5)) {
      boxMinMax(o, Vec3(-s / 2 + 0.01, s / 2 - 0.03, hs), Vec3(s / 2 - 0.01, s / 2, hs + bh));
    } else {
      for (int sx = -1; sx <= 1; sx += 2)
        boxMinMax(o, Vec3(sx * (s / 2 - ls) - ls / 2, s / 2 - ls * 1.5, hs), Vec3(sx * (s / 2 - ls) + ls / 2, s / 2 - ls / 2, hs + bh));
      boxMinMax(o, Vec3(-s / 2 + 0.01, s / 2 - ls * 1.5, hs + bh - 0.1), Vec3(s / 2 - 0.01, s / 2 - ls / 2, hs + bh));
    }
    o.height = hs + bh;
    return o;
  }

  Obj officeChair()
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

  Obj shelf()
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
      if (l > 0) boxMinMax(o, Vec3(-w / 2 + t, -d / 2 + 0.005, zb - t), Vec3(w / 2 - t, d / 2 - 0.006, zb));
      const double free_h = sp - t;
      const double u = rng_.uniform();
      if (u < 0.65) {
        // Books: a run of upright boxes of random width, height and depth.
        double x = -w / 2 + t + 0.003;
        const double xend = w / 2 - t - 0.003;
        while (x < xend - 0.015) {
          if (rng_.bernoulli(0.08)) { x += rng_.uniform(0.04, 0.2); continue; }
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

  Obj desk()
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
          boxMinMax(o, Vec3(s * w / 2 - (s > 0 ? 0.025 : 0.0), -d / 2 + 0.03, 0), Vec3(s * w / 2 + (s < 0 ? 0.025 : 0.0), d / 2 - 0.03, ht - 0.03));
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
      ell(o, Vec3(mx + 0.32, -0.18, ht + 0.015), Vec3(0.03, 0.055, 0.018));               // mouse
      if (w > 1.25) {
        Support s;
        const double xs = mx + mw / 2 + 0.1;
        s.top = Vec3(0.5 * (xs + w / 2 - 0.03), 0, ht);
        s.half = Vec2(0.5 * (w / 2 - 0.03 - xs), d / 2 - 0.04);
        s.clearance = 0.8;
        if (s.half.x() > 0.08) o.supports.push_back(s);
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
      boxMinMax(o, Vec3(x - 0.1, -0.1, 0.0), Vec3(x + 0.1, 0.32, 0.44), rng_.bernoulli(0.5) ? Material::Dark : Material::Diffuse);
    }
    return o;
  }

  Obj sofa(bool armchair)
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

  Obj tvUnit()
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
        if (sp.half.x() > 0.06) o.supports.push_back(sp);
      }
    }
    return o;
  }

  Obj bed()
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

  Obj cabinet(double w, double d, double h, double drawer_p, bool top_support)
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

  Obj floorLamp()
  {
    Obj o;
    const double r = rng_.uniform(0.12, 0.18), ph = rng_.uniform(1.25, 1.6);
    o.half = Vec2(r, r);
    cyl(o, Vec3(0, 0, 0.012), r, 0.012);
    cyl(o, Vec3(0, 0, ph / 2), 0.012, ph / 2);
    const double sr = rng_.uniform(0.14, 0.25), sh = rng_.uniform(0.2, 0.35);
    if (rng_.bernoulli(0.7)) cyl(o, Vec3(0, 0, ph + sh / 2 - 0.05), sr, sh / 2);
    else ell(o, Vec3(0, 0, ph + 0.05), Vec3(sr, sr, sh / 2));
    o.half = Vec2(std::max(r, sr), std::max(r, sr));
    o.height = ph + sh;
    return o;
  }

  Obj plant()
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

  Obj bin()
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

  Obj pillar()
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

  Obj boxes()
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

  Obj stool()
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

  Obj radiator(double w)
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

  /// Places chairs around a table (the chairs may reach under the table).
  void chairsAround(int table_id, const Obj& t, int count, bool office)
  {
    const Footprint* tf = nullptr;
    for (const Footprint& f : placed_)
      if (f.id == table_id) tf = &f;
    if (!tf) return;
    const Footprint table_fp = *tf;
    const Mat3 r = rotZ(table_fp.yaw);
    for (int k = 0; k < count; ++k) {
      const int side = rng_.uniformInt(0, 3);
      Vec2 local;
      double yaw_local;
      const double push = rng_.uniform(-0.15, 0.15);
      switch (side) {
      case 0: local = Vec2(rng_.uniform(-0.6, 0.6) * t.half.x(), -t.half.y() - 0.18 - push); yaw_local = kPi; break;
      case 1: local = Vec2(rng_.uniform(-0.6, 0.6) * t.half.x(), t.half.y() + 0.18 + push); yaw_local = 0; break;
      case 2: local = Vec2(t.half.x() + 0.18 + push, rng_.uniform(-0.5, 0.5) * t.half.y()); yaw_local = -kPi / 2; break;
      default: local = Vec2(-t.half.x() - 0.18 - push, rng_.uniform(-0.5, 0.5) * t.half.y()); yaw_local = kPi / 2; break;
      }
      const Vec3 w3 = r * Vec3(local.x(), local.y(), 0);
      Obj c = office ? officeChair() : chair();
      Footprint f;
      f.c = table_fp.c + Vec2(w3.x(), w3.y());
      f.h = c.half;
      f.yaw = table_fp.yaw + yaw_local + rng_.uniform(-0.25, 0.25);
      if (!footprintFits(f, table_id, 0.05)) continue;
      commit(c, f.c, f.yaw);
      placed_.back().id = table_id; // later chairs may also reach under the same table
    }
  }

  void furnish()
  {
    const double area = W_ * D_;
    const int target = std::max(3, static_cast<int>(std::lround(area * 0.4 * P_.furniture_density * rng_.uniform(0.7, 1.3))));
    int placed = 0;
    auto count = [&](int id) { if (id >= 0) ++placed; return id; };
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
        if (id < 0) count(placeAgainstWall(counter(std::max(0.8, L * 0.6), false), 40, -1, true));
      }
      if (rng_.bernoulli(0.8)) count(placeAgainstWall(tallUnit(true), 40));
      if (rng_.bernoulli(0.4)) count(placeAgainstWall(tallUnit(false), 30));
      if (area > 12 && rng_.bernoulli(0.25)) {
        // Island: a counter standing free, with stools.
        Obj island = counter(rng_.uniform(1.0, 1.8), false);
        const int id = count(placeFree(island, 40, 0.8));
        if (id >= 0)
          for (int s = 0; s < rng_.uniformInt(0, 3); ++s) count(placeFree(stool(), 20, 0.15));
      }
      if (area > 9 && rng_.bernoulli(0.7)) {
        Obj t = table();
        const int id = count(placeFree(t, 40, 0.6));
        if (id >= 0) chairsAround(id, t, rng_.uniformInt(1, 4), false);
      }
      if (rng_.bernoulli(0.6)) count(placeAgainstWall(bin(), 20));
      break;
    }
    case RoomType::Office: {
      const int desks = rng_.uniformInt(1, area > 15 ? 3 : 2);
      for (int k = 0; k < desks; ++k) {
        Obj d = desk();
        const int id = count(placeAgainstWall(d, 40));
        if (id >= 0 && rng_.bernoulli(0.85)) chairsAround(id, d, 1, true);
      }
      for (int k = 0; k < rng_.uniformInt(1, 2); ++k) count(placeAgainstWall(shelf(), 30));
      for (int k = 0; k < rng_.uniformInt(0, 2); ++k)
        count(placeAgainstWall(cabinet(rng_.uniform(0.4, 0.5), 0.6, rng_.uniform(0.7, 1.3), 1.0, true), 30));
      if (area > 12 && rng_.bernoulli(0.4)) {
        Obj t = table();
        const int id = count(placeFree(t, 30, 0.6));
        if (id >= 0) chairsAround(id, t, rng_.uniformInt(1, 4), rng_.bernoulli(0.5));
      }
      if (rng_.bernoulli(0.7)) count(placeFree(bin(), 20, 0.1));
      break;
    }
    case RoomType::Living: {
      count(placeAgainstWall(sofa(false), 40));
      for (int k = 0; k < rng_.uniformInt(0, 2); ++k) count(placeFree(sofa(true), 30, 0.4));
      count(placeFree(table(true), 30, 0.4));
      if (rng_.bernoulli(0.7)) count(placeAgainstWall(tvUnit(), 40));
      for (int k = 0; k < rng_.uniformInt(0, 2); ++k) count(placeAgainstWall(shelf(), 30));
      if (rng_.bernoulli(0.5)) count(placeFree(floorLamp(), 20, 0.2));
      if (rng_.bernoulli(0.4))
        count(placeAgainstWall(cabinet(rng_.uniform(0.8, 1.4), rng_.uniform(0.4, 0.5), rng_.uniform(0.75, 1.0), 0.6, true), 30));
      break;
    }
    case RoomType::Bedroom: {
      const int bid = count(placeAgainstWall(bed(), 60));
      if (bid >= 0) {
        // Nightstands next to the head of the bed.
        const Footprint bf = placed_.back();
        const Mat3 r = rotZ(bf.yaw);
        for (int s = -1; s <= 1; s += 2) {
          if (!rng_.bernoulli(0.7)) continue;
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
        count(placeAgainstWall(cabinet(rng_.uniform(0.8, 2.0), rng_.uniform(0.55, 0.62), std::min(H_ - 0.1, rng_.uniform(1.9, 2.2)), 0.0, false), 40));
      if (rng_.bernoulli(0.5))
        count(placeAgainstWall(cabinet(rng_.uniform(0.8, 1.4), rng_.uniform(0.4, 0.5), rng_.uniform(0.75, 1.0), 1.0, true), 30));
      if (rng_.bernoulli(0.4)) {
        Obj d = desk();
        const int id = count(placeAgainstWall(d, 30));
        if (id >= 0) chairsAround(id, d, 1, false);
      }
      break;
    }
    }
    // Fill up to the target with generic objects.
    for (int attempt = 0; placed < target && attempt < 4 * target; ++attempt) {
      const double u = rng_.uniform();
      int id = -1;
      if (u < 0.2) id = placeAgainstWall(shelf(), 20);
      else if (u < 0.35) id = placeFree(plant(), 20, 0.2);
      else if (u < 0.47) id = placeFree(boxes(), 20, 0.2);
      else if (u < 0.57) id = placeAgainstWall(bin(), 20);
      else if (u < 0.67) id = placeAgainstWall(cabinet(rng_.uniform(0.5, 1.2), rng_.uniform(0.35, 0.6), rng_.uniform(0.5, 1.1), 0.5, true), 20);
      else if (u < 0.75) id = placeFree(floorLamp(), 20, 0.2);
      else if (u < 0.83) id = placeFree(stool(), 20, 0.2);
      else if (u < 0.9) {
        Obj t = table(rng_.bernoulli(0.5));
        id = placeFree(t, 20, 0.5);
      } else if (u < 0.95 && area > 12) id = placeFree(pillar(), 20, 0.8);
      else id = placeAgainstWall(tallUnit(false), 20);
      if (id >= 0) ++placed;
    }
    // Radiators below some windows.
    for (const Opening& op : openings_) {
      if (op.kind != Opening::Window || op.z0 < 0.65 || !rng_.bernoulli(0.5)) continue;
      Obj r = radiator(std::min(op.s1 - op.s0, rng_.uniform(0.6, 1.2)));
      if (r.height > op.z0 - 0.05) continue;
      const Vec3 c = wallPoint(op.wall, 0.5 * (op.s0 + op.s1), 0, 0.1);
      Footprint f;
      f.c = Vec2(c.x(), c.y());
      f.h = r.half;
      f.yaw = yawFacingFrom(op.wall);
      if (footprintFits(f, -1, 0.02)) commit(r, f.c, f.yaw);
    }
    for (const Support& s : supports_) clutter(s);
    floorClutter();
  }

  /// Small things on the floor (boxes, bags, bins, shoes, toys) between the furniture.
  void floorClutter()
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
        if (item.prims.empty()) continue;
      }
      Footprint f;
      f.h = item.half;
      f.yaw = rng_.uniform(0, 2 * kPi);
      f.c = Vec2(rng_.uniform(0.1, W_ - 0.1), rng_.uniform(0.1, D_ - 0.1));
      if (!footprintFits(f, -1, 0.03)) continue;
      commit(item, f.c, f.yaw);
      ++k;
    }
  }

  // ------------------------------------------------------------------ clutter
  void clutter(const Support& s)
  {
    const double area = 4 * s.half.x() * s.half.y();
    const int n = static_cast<int>(std::lround(area * 30.0 * P_.clutter_density * rng_.uniform(0.4, 1.3)));
    std::vector<Eigen::Vector3d> circles; // local x, y, radius
    const Mat3 r = rotZ(s.yaw);
    for (int attempt = 0; attempt < 3 * n && static_cast<int>(circles.size()) < n; ++attempt) {
      Obj item = clutterItem(s.clearance - 0.01);
      if (item.prims.empty()) continue;
      const double rad = item.half.norm();
      if (rad > std::min(s.half.x(), s.half.y())) continue;
      const double x = rng_.uniform(-s.half.x() + rad, s.half.x() - rad);
      const double y = rng_.uniform(-s.half.y() + rad, s.half.y() - rad);
      bool ok = true;
      for (const Eigen::Vector3d& c : circles)
        if (std::hypot(c.x() - x, c.y() - y) < c.z() + rad + 0.01) { ok = false; break; }
      if (!ok) continue;
      circles.emplace_back(x, y, rad);
      const Mat3 ry = r * rotZ(rng_.uniform(0, 2 * kPi));
      const Vec3 pos = s.top + r * Vec3(x, y, 0);
      const int id = next_id_++;
      const bool dark = rng_.bernoulli(P_.dark_probability);
      for (Primitive p : item.prims) {
        p.center = ry * p.center + pos;
        p.rotation = ry * p.rotation;
        p.object_id = id;
        if (dark && p.material == Material::Diffuse) p.material = Material::Dark;
        scene_.primitives.push_back(p);
      }
    }
  }

  /// A small object standing on z = 0 of its local frame, at most max_h tall (empty if none fits).
  Obj clutterItem(double max_h)
  {
    Obj o;
    const double u = rng_.uniform();
    auto fits = [&](double h) { return h <= max_h; };
    if (u < 0.15) { // mug
      const double r = rng_.uniform(0.035, 0.05), h = rng_.uniform(0.08, 0.12);
      if (!fits(h)) return o;
      cyl(o, Vec3(0, 0, h / 2), r, h / 2);
      box(o, Vec3(r + 0.012, 0, h / 2), Vec3(0.012, 0.006, h / 3));
      o.half = Vec2(r + 0.025, r);
    } else if (u < 0.3) { // bottle
      const double r = rng_.uniform(0.028, 0.045), h = rng_.uniform(0.16, 0.26), nh = rng_.uniform(0.05, 0.09);
      if (!fits(h + nh)) return o;
      cyl(o, Vec3(0, 0, h / 2), r, h / 2);
      cyl(o, Vec3(0, 0, h + nh / 2), rng_.uniform(0.01, 0.016), nh / 2);
      o.half = Vec2(r, r);
    } else if (u < 0.42) { // jar, can, vase, pot
      const double r = rng_.uniform(0.03, 0.13), h = rng_.uniform(0.06, 0.3);
      if (!fits(h)) return o;
      cyl(o, Vec3(0, 0, h / 2), r, h / 2);
      if (rng_.bernoulli(0.3)) ell(o, Vec3(0, 0, h), Vec3(r * 0.9, r * 0.9, 0.02));
      o.half = Vec2(r, r);
    } else if (u < 0.62) { // boxes: cereal, tissues, books lying flat, electronics
      const double a = rng_.uniform(0.05, 0.32), b = rng_.uniform(0.04, 0.25), h = rng_.uniform(0.02, 0.3);
      if (!fits(h)) return o;
      boxMinMax(o, Vec3(-a / 2, -b / 2, 0), Vec3(a / 2, b / 2, h));
      o.half = Vec2(a / 2, b / 2);
    } else if (u < 0.72) { // stack of books or magazines
      const int n = rng_.uniformInt(2, 5);
      double z = 0, ext = 0;
      for (int k = 0; k < n; ++k) {
        const double a = rng_.uniform(0.14, 0.3), b = rng_.uniform(0.1, 0.22), h = rng_.uniform(0.01, 0.05);
        if (!fits(z + h)) break;
        box(o, Vec3(0, 0, z + h / 2), Vec3(a / 2, b / 2, h / 2), Material::Diffuse, rotZ(rng_.uniform(-0.3, 0.3)));
        z += h;
        ext = std::max(ext, 0.5 * std::hypot(a, b));
      }
      o.half = Vec2(ext, ext) / std::sqrt(2.0);
    } else if (u < 0.8) { // bowl with fruit
      const double r = rng_.uniform(0.08, 0.15);
      if (!fits(0.12)) return o;
      ell(o, Vec3(0, 0, 0.035), Vec3(r, r, 0.035));
      for (int k = 0; k < rng_.uniformInt(0, 4); ++k) {
        const double fr = rng_.uniform(0.03, 0.045), a = rng_.uniform(0, 2 * kPi);
        ell(o, Vec3(0.5 * r * std::cos(a), 0.5 * r * std::sin(a), 0.06 + fr * 0.6), Vec3(fr, fr, fr));
      }
      o.half = Vec2(r, r);
    } else if (u < 0.86) { // ball / fruit / ornament
      const double r = rng_.uniform(0.03, 0.1);
      if (!fits(2 * r)) return o;
      ell(o, Vec3(0, 0, r), Vec3(r, r, r * rng_.uniform(0.8, 1.0)));
      o.half = Vec2(r, r);
    } else if (u < 0.91) { // plate stack
      const double r = rng_.uniform(0.09, 0.14), h = rng_.uniform(0.015, 0.07);
      if (!fits(h)) return o;
      cyl(o, Vec3(0, 0, h / 2), r, h / 2);
      o.half = Vec2(r, r);
    } else if (u < 0.95) { // laptop, open
      if (!fits(0.25)) return o;
      boxMinMax(o, Vec3(-0.16, -0.11, 0), Vec3(0.16, 0.11, 0.018));
      const double tilt = rng_.uniform(0.1, 0.45);
      box(o, Vec3(0, 0.11 + 0.11 * std::sin(tilt), 0.018 + 0.11 * std::cos(tilt)), Vec3(0.16, 0.005, 0.11),
          Material::Diffuse, rotX(-tilt));
      o.half = Vec2(0.17, 0.2);
    } else { // small plant or desk lamp
      if (!fits(0.4)) return o;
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

  // ------------------------------------------------------------------ walls and ceiling
  bool wallSpotFree(int w, double s0, double s1, double z0, double z1) const
  {
    const double L = wall(w).length;
    if (s0 < 0.1 || s1 > L - 0.1 || z0 < 0.05 || z1 > H_ - 0.05) return false;
    for (const Opening& o : openings_)
      if (o.wall == w && s0 < o.s1 + 0.1 && s1 > o.s0 - 0.1 && z0 < o.z1 + 0.1 && z1 > o.z0 - 0.1) return false;
    // Not behind furniture that reaches this height.
    Footprint f;
    const Vec3 c = wallPoint(w, 0.5 * (s0 + s1), 0, 0.05);
    f.c = Vec2(c.x(), c.y());
    f.h = Vec2(0.5 * (s1 - s0), 0.05);
    f.yaw = std::atan2(wall(w).t.y(), wall(w).t.x());
    for (const Footprint& p : placed_)
      if (p.height > z0 - 0.05 && overlaps(f, p, 0.02)) return false;
    for (const WallItem& it : wall_items_)
      if (it.wall == w && s0 < it.s1 + 0.05 && s1 > it.s0 - 0.05 && z0 < it.z1 + 0.05 && z1 > it.z0 - 0.05) return false;
    return true;
  }

  void wallDecor()
  {
    const int n = rng_.uniformInt(2, 8);
    for (int k = 0, attempt = 0; k < n && attempt < 60; ++attempt) {
      const int w = rng_.uniformInt(0, 3);
      const double L = wall(w).length;
      const double u = rng_.uniform();
      double ww, hh, zc, th;
      int kind;
      if (u < 0.55) { kind = 0; ww = rng_.uniform(0.2, 1.0); hh = rng_.uniform(0.2, 0.8); zc = rng_.uniform(1.1, 1.8); th = rng_.uniform(0.015, 0.04); }
      else if (u < 0.65) { kind = 1; ww = hh = 2 * rng_.uniform(0.12, 0.2); zc = rng_.uniform(1.7, 2.1); th = 0.04; }
      else if (u < 0.78) { kind = 2; ww = rng_.uniform(0.5, 1.1); hh = 0.3; zc = rng_.uniform(1.2, 1.8); th = rng_.uniform(0.18, 0.28); }
      else if (u < 0.88) { kind = 3; ww = rng_.uniform(0.8, 1.4); hh = ww * 0.58; zc = rng_.uniform(1.1, 1.6); th = 0.05; }
      else { kind = 4; ww = 0.08; hh = 0.08; zc = rng_.bernoulli(0.5) ? 1.1 : 0.3; th = 0.01; }
      const double s = rng_.uniform(ww / 2 + 0.1, std::max(ww / 2 + 0.11, L - ww / 2 - 0.1));
      if (!wallSpotFree(w, s - ww / 2, s + ww / 2, zc - hh / 2, zc + hh / 2)) continue;
      const Mat3 r = rotZ(std::atan2(wall(w).t.y(), wall(w).t.x()));
      auto put = [&](double ds, double dz, double off, const Vec3& half, Material m) {
        Primitive p = makePrim(Shape::Box, wallPoint(w, s + ds, zc + dz, off), half, r, m);
        p.object_id = next_id_;
        scene_.primitives.push_back(p);
      };
      if (kind == 0) {
        put(0, 0, th / 2, Vec3(ww / 2, th / 2, hh / 2), Material::Diffuse);
        if (rng_.bernoulli(0.5)) put(0, 0, th + 0.002, Vec3(ww / 2 - 0.04, 0.004, hh / 2 - 0.04), Material::Diffuse);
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

  void ceilingLights()
  {
    if (!has_ceiling_) return;
    const int n = rng_.uniformInt(0, 3);
    for (int k = 0; k < n; ++k) {
      const Vec3 c(rng_.uniform(0.5, W_ - 0.5), rng_.uniform(0.5, D_ - 0.5), H_);
      Primitive p;
      if (rng_.bernoulli(0.5)) {
        const double r = rng_.uniform(0.12, 0.3), h = rng_.uniform(0.04, 0.12);
        p = makePrim(Shape::Cylinder, c - Vec3(0, 0, h / 2), Vec3(r, r, h / 2), Mat3::Identity(), Material::Diffuse);
      } else {
        const double drop = rng_.uniform(0.4, std::max(0.45, H_ - 2.2));
        Primitive cord = makePrim(Shape::Cylinder, c - Vec3(0, 0, drop / 2), Vec3(0.006, 0.006, drop / 2), Mat3::Identity(),
                                  Material::Diffuse);
        cord.object_id = next_id_;
        scene_.primitives.push_back(cord);
        const double r = rng_.uniform(0.12, 0.25);
        p = makePrim(Shape::Ellipsoid, c - Vec3(0, 0, drop + r * 0.4), Vec3(r, r, r * 0.5), Mat3::Identity(), Material::Diffuse);
      }
      p.object_id = next_id_++;
      scene_.primitives.push_back(p);
    }
  }

  const SceneParams& P_;
  Rng& rng_;
  Scene& scene_;
  double W_ = 4, D_ = 4, H_ = 2.6, thickness_ = 0.15;
  bool has_ceiling_ = true;
  bool skirting_decided_ = false, has_skirting_ = false;
  double skirting_h_ = 0.08;
  int next_id_ = 0;
  std::vector<Opening> openings_;
  struct WallItem {
    int wall;
    double s0, s1, z0, z1;
  };
  std::vector<Footprint> placed_, keepouts_;
  std::vector<WallItem> wall_items_;
  std::vector<Support> supports_;
};

} // namespace

SceneGenerator::SceneGenerator(const SceneParams& params, std::uint64_t seed) : params_(params), seed_(seed) {}

Scene SceneGenerator::makeScene(int index) const
{
  Scene scene;
  scene.index = index;
  Rng rng(hashKey(seed_, 0x5CE7E, static_cast<std::uint64_t>(index)));
  RoomBuilder builder(params_, rng, scene);
  builder.build();
  scene.build();
  return scene;
}

} // namespace synth
} // namespace pcl_dgr
