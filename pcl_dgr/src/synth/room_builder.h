#pragma once
// The room generator behind SceneGenerator (internal to the synth room).
//
// Each object is assembled in its own local frame (x: width, y: depth with the back at +y, z up,
// footprint centred on the origin) and then placed on the floor with a yaw. Placement is
// rejection sampling on 2D oriented footprints (separating-axis test), which keeps objects from
// interpenetrating without any CSG. Objects that stand against a wall never cover a door and
// only stand below a window's sill.
//
// Every random number of a room comes from one Rng, in the order RoomBuilder::build() calls the
// steps; the steps live in separate files, but the order of their draws is what defines the rooms
// of a seed (test_golden.cpp pins it).
#include <pcl_dgr/synth/random.h>
#include <pcl_dgr/synth/scene.h>
#include <pcl_dgr/synth/scene_generator.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <vector>

namespace pcl_dgr {
namespace synth {
namespace detail {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
constexpr double kPi = 3.14159265358979323846;

inline Mat3 rotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }
inline Mat3 rotX(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }

/// 2D oriented footprint of a placed object (or of a zone that must stay clear).
struct Footprint {
  Vec2 c = Vec2::Zero();
  Vec2 h = Vec2::Zero();
  double yaw = 0;
  double height = 0;
  int id = -1;
};

/// Whether two footprints intersect once `a` is grown by `margin` (separating-axis test).
bool overlaps(const Footprint& a, const Footprint& b, double margin);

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

inline Primitive makePrim(Shape s, const Vec3& c, const Vec3& h, const Mat3& r, Material m)
{
  Primitive p;
  p.shape = s;
  p.center = c;
  p.half_size = h;
  p.rotation = r;
  p.material = m;
  return p;
}

inline void box(Obj& o, const Vec3& c, const Vec3& h, Material m = Material::Diffuse, const Mat3& r = Mat3::Identity())
{
  o.prims.push_back(makePrim(Shape::Box, c, h, r, m));
}
inline void cyl(Obj& o, const Vec3& c, double radius, double half_h, Material m = Material::Diffuse,
                const Mat3& r = Mat3::Identity())
{
  o.prims.push_back(makePrim(Shape::Cylinder, c, Vec3(radius, radius, half_h), r, m));
}
inline void ell(Obj& o, const Vec3& c, const Vec3& radii, Material m = Material::Diffuse,
                const Mat3& r = Mat3::Identity())
{
  o.prims.push_back(makePrim(Shape::Ellipsoid, c, radii, r, m));
}
/// Box given by its min/max corners (axis-aligned in the object frame).
inline void boxMinMax(Obj& o, const Vec3& lo, const Vec3& hi, Material m = Material::Diffuse)
{
  box(o, 0.5 * (lo + hi), 0.5 * (hi - lo), m);
}

/// A door, window or niche in wall `wall`, from s0 to s1 along it and from z0 to z1 in height;
/// `depth` is the wall thickness for doors and windows, the recess for niches.
struct Opening {
  enum Kind { Door, Window, Niche } kind = Door;
  int wall = 0;
  double s0 = 0, s1 = 0, z0 = 0, z1 = 0;
  double depth = 0.15;
};

/// Builds one room into a Scene, drawing every random number from `rng`.
class RoomBuilder {
public:
  RoomBuilder(const SceneParams& p, Rng& rng, Scene& scene) : P_(p), rng_(rng), scene_(scene) {}

  /// The whole room: shell, furniture, clutter, wall decorations, ceiling lights.
  void build();

private:
  // Walls are numbered 0..3 counter-clockwise from the one along y = 0; s runs along a wall in
  // the direction t, n points into the room.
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
  Vec3 wallT(int w) const
  {
    const Wall wl = wall(w);
    return Vec3(wl.t.x(), wl.t.y(), 0);
  }
  Vec3 wallN(int w) const
  {
    const Wall wl = wall(w);
    return Vec3(wl.n.x(), wl.n.y(), 0);
  }
  /// Yaw that turns an object's back (+y) towards wall w.
  double yawFacingFrom(int w) const
  {
    const Vec2 n = wall(w).n;
    return std::atan2(n.x(), -n.y());
  }

  // room_shell.cpp: size, openings, floor, walls, ceiling, what lies behind the openings.
  void chooseRoom();
  bool openingFree(int w, double s0, double s1, double z0, double z1) const;
  void chooseOpenings();
  void addShell(Primitive p);
  void buildShell();
  void skirting(int w);
  void openingGeometry(const Opening& o);
  /// Places an object at a 3D position without a footprint check (door leaves). A closed leaf
  /// belongs to the wall (id -1); an open one stands in the room and must be avoided by the camera.
  void commitShellObj(const Obj& o, const Vec3& pos, double yaw, bool in_room);

  // furniture_placement.cpp: rejection sampling of footprints on the floor.
  bool footprintFits(const Footprint& f, int ignore_id, double margin) const;
  /// Moves the object into the world and records its footprint and supports.
  int commit(Obj o, const Vec2& pos, double yaw);
  /// Against a wall (back to the wall). Returns the object id or -1.
  int placeAgainstWall(const Obj& o, int tries, int wall_only = -1, bool prefer_corner = false);
  double randomYaw();
  /// Free-standing, with random position and yaw. Returns the object id or -1.
  int placeFree(const Obj& o, int tries, double margin = 0.25);
  /// Places chairs around a table (the chairs may reach under the table).
  void chairsAround(int table_id, const Obj& t, int count, bool office);

  // furniture_cabinets.cpp: carcasses with doors, drawers or shelves.
  void handleV(Obj& o, double x, double y, double z, double len);
  void handleH(Obj& o, double x, double y, double z, double len);
  /// Fronts (doors or drawer stacks) over the front face y = yf of a carcass from z0 to z1.
  void fronts(Obj& o, double x0, double x1, double yf, double z0, double z1, double unit_w, double drawer_p,
              bool handle_top = true);
  Obj counter(double L, bool wall_cabinets);
  Obj tallUnit(bool fridge);
  Obj shelf();
  Obj desk();
  Obj tvUnit();
  Obj cabinet(double w, double d, double h, double drawer_p, bool top_support);

  // furniture_seating.cpp: tables and what people sit or lie on.
  Obj table(bool low = false);
  Obj chair();
  Obj officeChair();
  Obj stool();
  Obj sofa(bool armchair);
  Obj bed();

  // furniture_extras.cpp: the objects that fill a room up to its count, and radiators.
  Obj floorLamp();
  Obj plant();
  Obj bin();
  Obj pillar();
  Obj boxes();
  Obj radiator(double w);

  // furnishing.cpp: what goes into a room of each type.
  void furnish();

  // clutter.cpp: small objects on support surfaces and on the floor.
  /// Small things on the floor (boxes, bags, bins, shoes, toys) between the furniture.
  void floorClutter();
  void clutter(const Support& s);
  /// A small object standing on z = 0 of its local frame, at most max_h tall (empty if none fits).
  Obj clutterItem(double max_h);

  // wall_ceiling_decor.cpp: pictures, clocks, shelves, screens, switches; ceiling lights.
  bool wallSpotFree(int w, double s0, double s1, double z0, double z1) const;
  void wallDecor();
  void ceilingLights();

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

} // namespace detail
} // namespace synth
} // namespace pcl_dgr
