// Synthetic streets scanned by a spinning LiDAR on a car (see street_scan.h and
// docs/synthetic_data.md, "Streets").
#include <pcl_dgr/omp_threads.h>
#include "progress.h"

#include <pcl_dgr/synth/overlap.h>
#include <pcl_dgr/synth/random.h>
#include <pcl_dgr/synth/street_scan.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace pcl_dgr {
namespace synth {

namespace {

using detail::report;
using detail::runTasks;
using detail::secondsSince;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
constexpr double kPi = 3.14159265358979323846;
constexpr std::uint64_t kStreetDomain = 0x5712EE75ull; // keeps street streams apart from rooms and objects
constexpr double kUTurnSeconds = 8;                    // between the two laps

Mat3 rotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

/// Rotation that tilts the z axis onto the normal of the ground z = sx x + sy y.
Mat3 groundTilt(double sx, double sy)
{
  return Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), Vec3(-sx, -sy, 1.0).normalized()).toRotationMatrix();
}

/// Lays primitives in a frame attached to the ground: local x along `heading`, z up.
class Builder {
public:
  Builder(Scene& scene, double sx, double sy) : scene_(scene), sx_(sx), sy_(sy), tilt_(groundTilt(sx, sy)) {}

  double ground(double x, double y) const { return sx_ * x + sy_ * y; }
  const Mat3& tilt() const { return tilt_; }

  /// A primitive whose local frame is (x, y) on the ground rotated by `heading`; `local` is the
  /// centre relative to the ground point; `upright` keeps it vertical (buildings, poles, trunks)
  /// instead of following the slope (kerbs, cars).
  void add(Shape shape, Material m, double x, double y, double heading, const Vec3& local, const Vec3& half,
           bool upright, const Mat3& extra = Mat3::Identity(), std::vector<Rect2> holes = {})
  {
    Primitive p;
    p.shape = shape;
    p.material = m;
    const Mat3 yaw = rotZ(heading);
    const Mat3 frame = upright ? yaw : Mat3(tilt_ * yaw);
    p.center = Vec3(x, y, ground(x, y)) + frame * local;
    p.rotation = frame * extra;
    p.half_size = half;
    p.holes = std::move(holes);
    p.object_id = object_;
    scene_.primitives.push_back(std::move(p));
  }
  void nextObject() { ++object_; }

private:
  Scene& scene_;
  double sx_, sy_;
  Mat3 tilt_;
  int object_ = 0;
};

/// Rotation of a Quad (local z = its normal) standing vertically, facing -y of the frame.
const Mat3& facadeRotation()
{
  static const Mat3 r = [] {
    Mat3 m;
    m.col(0) = Vec3::UnitX();
    m.col(1) = Vec3::UnitZ();
    m.col(2) = Vec3::UnitX().cross(Vec3::UnitZ()); // -y: toward the street
    return m;
  }();
  return r;
}

/// Cylinder along the local y axis (wheels).
const Mat3& alongY()
{
  static const Mat3 r = Eigen::AngleAxisd(kPi / 2, Vec3::UnitX()).toRotationMatrix();
  return r;
}

void car(Builder& b, Rng& rng, double x, double y, double heading, Material body = Material::Diffuse)
{
  const bool van = rng.bernoulli(0.15);
  const double len = van ? rng.uniform(4.8, 5.6) : rng.uniform(3.9, 4.9);
  const double wid = rng.uniform(1.7, 1.95);
  const double bh = rng.uniform(0.55, 0.8);
  const double ch = van ? rng.uniform(0.9, 1.2) : rng.uniform(0.42, 0.58);
  const double clearance = 0.3;
  b.add(Shape::Box, body, x, y, heading, Vec3(0, 0, clearance + bh / 2), Vec3(len / 2, wid / 2, bh / 2), false);
  const double cabin_len = van ? len * 0.42 : len * rng.uniform(0.25, 0.32);
  const double cabin_x = van ? len * 0.06 : rng.uniform(-0.35, 0.0);
  b.add(Shape::Box, Material::Dark, x, y, heading, Vec3(cabin_x, 0, clearance + bh + ch / 2),
        Vec3(cabin_len, wid / 2 - 0.08, ch / 2), false);
  const double r = rng.uniform(0.29, 0.36);
  for (int fx = -1; fx <= 1; fx += 2)
    for (int fy = -1; fy <= 1; fy += 2)
      b.add(Shape::Cylinder, Material::Dark, x, y, heading, Vec3(fx * (len / 2 - 0.8), fy * (wid / 2 - 0.1), r),
            Vec3(r, r, 0.11), false, alongY());
  b.nextObject();
}

void tree(Builder& b, Rng& rng, double x, double y)
{
  const double trunk_h = rng.uniform(1.8, 3.5), trunk_r = rng.uniform(0.1, 0.28);
  b.add(Shape::Cylinder, Material::Diffuse, x, y, 0, Vec3(0, 0, trunk_h / 2 - 0.2),
        Vec3(trunk_r, trunk_r, trunk_h / 2 + 0.2), true);
  const double cr = rng.uniform(1.4, 3.4), ch = cr * rng.uniform(0.8, 1.4);
  const Vec3 centre(0, 0, trunk_h + ch * 0.8);
  const int clumps = 10 + static_cast<int>(cr * 7);
  for (int k = 0; k < clumps; ++k) {
    Vec3 u;
    do
      u = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    while (u.squaredNorm() > 1);
    const double s = rng.uniform(0.35, 0.9) * std::min(1.0, cr / 2.0);
    b.add(Shape::Ellipsoid, Material::Foliage, x, y, rng.uniform(0, kPi),
          centre + Vec3(u.x() * cr, u.y() * cr, u.z() * ch),
          Vec3(s * rng.uniform(0.8, 1.4), s * rng.uniform(0.8, 1.4), s * rng.uniform(0.6, 1.0)), true);
  }
  b.nextObject();
}

void pole(Builder& b, Rng& rng, double x, double y, double road_heading)
{
  if (rng.bernoulli(0.6)) { // street light with an arm over the road
    const double h = rng.uniform(6, 9), r = rng.uniform(0.07, 0.13);
    b.add(Shape::Cylinder, Material::Diffuse, x, y, 0, Vec3(0, 0, h / 2 - 0.2), Vec3(r, r, h / 2 + 0.2), true);
    const double arm = rng.uniform(1.0, 2.2);
    b.add(Shape::Box, Material::Diffuse, x, y, road_heading, Vec3(0, -arm / 2, h - 0.1), Vec3(0.05, arm / 2, 0.05),
          true);
    b.add(Shape::Box, Material::Diffuse, x, y, road_heading, Vec3(0, -arm, h - 0.2), Vec3(0.25, 0.12, 0.08), true);
  } else { // sign
    const double h = rng.uniform(2.2, 3.0);
    b.add(Shape::Cylinder, Material::Diffuse, x, y, 0, Vec3(0, 0, h / 2 - 0.2), Vec3(0.04, 0.04, h / 2 + 0.2), true);
    const double s = rng.uniform(0.3, 0.45);
    b.add(Shape::Box, Material::Diffuse, x, y, road_heading + rng.uniform(-0.3, 0.3), Vec3(0, 0, h + s * 0.8),
          Vec3(s, 0.02, s), true);
  }
  b.nextObject();
}

/// A building whose facade starts at frame origin (x, y), facing -y of `heading` (toward the road).
void building(Builder& b, Rng& rng, double x, double y, double heading, double width, double depth, double height)
{
  const double recess = rng.uniform(0.12, 0.35);
  const double below = 2.0; // reaches below the sloped ground
  b.add(Shape::Box, Material::Diffuse, x, y, heading, Vec3(0, recess + depth / 2, (height - below) / 2),
        Vec3(width / 2, depth / 2, (height + below) / 2), true);
  // Facade with window holes; rays through a hole meet the body `recess` behind.
  std::vector<Rect2> holes;
  const double floor_h = rng.uniform(2.8, 3.6);
  const int floors = std::max(1, static_cast<int>(height / floor_h));
  const double win_w = rng.uniform(0.9, 1.8), win_h = rng.uniform(1.1, 1.7);
  const double pitch = win_w + rng.uniform(0.8, 2.4);
  const int per_floor = std::max(0, static_cast<int>((width - 1.0) / pitch));
  const double first = -0.5 * (per_floor - 1) * pitch;
  const double quad_bottom = -1.5, quad_h = height - quad_bottom;
  const double qc = quad_bottom + quad_h / 2; // quad centre height
  const bool shop = rng.bernoulli(0.4);
  for (int f = 0; f < floors; ++f) {
    const bool shop_floor = shop && f == 0;
    const double sill = f * floor_h + (shop_floor ? 0.35 : 0.9);
    const double wh = shop_floor ? std::min(2.4, floor_h - 0.6) : win_h;
    if (sill + wh > height - 0.3)
      break;
    const int n = shop_floor ? std::max(1, static_cast<int>(width / 4.5)) : per_floor;
    const double p = shop_floor ? width / n : pitch;
    const double w = shop_floor ? p - 1.0 : win_w;
    const double start = -0.5 * (n - 1) * p;
    for (int k = 0; k < n; ++k) {
      const double cx = shop_floor ? start + k * p : first + k * pitch;
      if (w <= 0.2 || std::abs(cx) + w / 2 > width / 2 - 0.2)
        continue;
      holes.push_back({cx - w / 2, sill - qc, cx + w / 2, sill + wh - qc});
    }
  }
  b.add(Shape::Quad, Material::Diffuse, x, y, heading, Vec3(0, 0, qc), Vec3(width / 2, quad_h / 2, 0), true,
        facadeRotation(), std::move(holes));
  if (rng.bernoulli(0.5)) // cornice
    b.add(Shape::Box, Material::Diffuse, x, y, heading, Vec3(0, 0.05, height - 0.15), Vec3(width / 2 + 0.15, 0.3, 0.15),
          true);
  if (floors > 1 && rng.bernoulli(0.35)) { // balconies
    for (int f = 1; f < floors; ++f)
      for (int k = 0; k < per_floor; ++k) {
        if (!rng.bernoulli(0.5))
          continue;
        const double cx = first + k * pitch, z = f * floor_h;
        const double deep = rng.uniform(0.8, 1.4);
        b.add(Shape::Box, Material::Diffuse, x, y, heading, Vec3(cx, -deep / 2, z),
              Vec3(win_w / 2 + 0.4, deep / 2, 0.08), true);
        b.add(Shape::Box, Material::Diffuse, x, y, heading, Vec3(cx, -deep + 0.02, z + 0.5),
              Vec3(win_w / 2 + 0.4, 0.02, 0.45), true);
      }
  }
  b.nextObject();
}

} // namespace

std::string validate(const StreetScanParams& p)
{
  std::ostringstream e;
  if (p.num_streets < 1)
    e << "num_streets must be >= 1; ";
  if (!(p.min_block >= 40 && p.max_block >= p.min_block && p.max_block <= 1000))
    e << "need 40 <= min_block <= max_block <= 1000 (m); ";
  if (!(p.scan_spacing > 0.1))
    e << "scan_spacing must be > 0.1 m; ";
  if (!(p.min_speed >= 0 && p.max_speed >= p.min_speed && p.max_speed <= 40))
    e << "need 0 <= min_speed <= max_speed <= 40 (m/s); ";
  if (!(p.sensor_height > 0.3 && p.sensor_height < 5))
    e << "sensor_height must be in (0.3, 5) m; ";
  if (p.moving_cars < 0)
    e << "moving_cars must be >= 0; ";
  if (p.num_pairs < 0)
    e << "num_pairs must be >= 0; ";
  if (!(p.min_distance >= 0 && p.max_distance > p.min_distance))
    e << "need 0 <= min_distance < max_distance; ";
  if (!(p.bin_width > 0))
    e << "bin_width must be > 0; ";
  if (!(p.revisit_share >= 0 && p.revisit_share <= 1))
    e << "revisit_share must be in [0, 1]; ";
  if (!(p.overlap_threshold > 0))
    e << "overlap_threshold must be > 0; ";
  if (p.lidar.elevations_deg.empty() || p.lidar.columns < 16 || !(p.lidar.max_range > p.lidar.min_range))
    e << "the LiDAR model needs beams, at least 16 columns and min_range < max_range; ";
  std::string s = e.str();
  if (!s.empty())
    s.resize(s.size() - 2);
  return s;
}

double loopLength(const Street& s)
{
  const double rc = s.corner_radius;
  return 2 * (s.length - 2 * rc) + 2 * (s.width - 2 * rc) + 2 * kPi * rc;
}

Eigen::Vector3d loopPoint(const Street& s, double arc, int lane, double* heading)
{
  const double total = loopLength(s), rc = s.corner_radius;
  arc = std::fmod(arc, total);
  if (arc < 0)
    arc += total;
  const double a = s.length - 2 * rc, w = s.width - 2 * rc, q = kPi * rc / 2;
  // Four straights (counter-clockwise, starting at (rc, 0) heading +x), each followed by a corner.
  const double straight[4] = {a, w, a, w};
  const Eigen::Vector2d start[4] = {{rc, 0}, {s.length, rc}, {s.length - rc, s.width}, {0, s.width - rc}};
  const Eigen::Vector2d centre[4] = {{s.length - rc, rc}, {s.length - rc, s.width - rc}, {rc, s.width - rc}, {rc, rc}};
  Eigen::Vector2d c;
  double h = 0;
  for (int k = 0; k < 4; ++k) {
    const double dir = k * kPi / 2;
    if (arc <= straight[k]) {
      c = start[k] + arc * Eigen::Vector2d(std::cos(dir), std::sin(dir));
      h = dir;
      break;
    }
    arc -= straight[k];
    if (arc <= q || k == 3) {
      const double turned = std::min(arc, q) / rc;
      const double phi = dir - kPi / 2 + turned; // angle around the corner's centre
      c = centre[k] + rc * Eigen::Vector2d(std::cos(phi), std::sin(phi));
      h = dir + turned;
      break;
    }
    arc -= q;
  }
  // Lane 0 lies on the right of the counter-clockwise direction (outward), lane 1 inward.
  const Eigen::Vector2d right(std::sin(h), -std::cos(h));
  const double offset = lane == 0 ? s.lane_offset : -s.lane_offset;
  const Eigen::Vector2d p = c + offset * right;
  if (heading)
    *heading = h;
  return Vec3(p.x(), p.y(), s.slope_x * p.x() + s.slope_y * p.y());
}

Street makeStreet(const StreetScanParams& p, std::uint64_t seed, int index)
{
  Rng rng(hashKey(seed, kStreetDomain, static_cast<std::uint64_t>(index)));
  Street s;
  s.length = rng.uniform(p.min_block, p.max_block);
  s.width = rng.uniform(p.min_block, p.max_block);
  const double half_road = rng.uniform(5.5, 7.5);
  const double sidewalk = rng.uniform(2.0, 4.0);
  const double kerb = rng.uniform(0.1, 0.18);
  s.corner_radius = half_road + sidewalk + rng.uniform(2, 6);
  s.lane_offset = (half_road - 2.2) / 2;
  s.slope_x = rng.uniform(-0.04, 0.04);
  s.slope_y = rng.uniform(-0.04, 0.04);
  s.scene.index = index;
  s.scene.room_size = Vec3(s.length, s.width, 40);
  s.scene.global_quad_half_size = 100; // only the ground
  Builder b(s.scene, s.slope_x, s.slope_y);

  const double margin = 120;
  const double cx = s.length / 2, cy = s.width / 2;
  b.add(Shape::Quad, Material::Diffuse, cx, cy, 0, Vec3::Zero(), Vec3(cx + margin, cy + margin, 0), false);
  b.nextObject();

  const double park_density = rng.uniform(0.25, 0.8);
  const double tree_density = rng.bernoulli(0.7) ? rng.uniform(0.3, 1.0) : 0.0;
  const double total = loopLength(s);
  const double rc = s.corner_radius;
  // Kerbed sidewalks on both sides, in pieces of at most 4 m so that corners follow the arc.
  for (double a = 0; a < total; a += 4.0) {
    const double len = std::min(4.0, total - a);
    double h0;
    const Vec3 centre = loopPoint(s, a + len / 2, 0, &h0); // before h0 is read: operands of - are unsequenced
    const Vec3 c = centre - s.lane_offset * Vec3(std::sin(h0), -std::cos(h0), 0);
    for (int side = -1; side <= 1; side += 2) {
      const double lateral = side * (half_road + sidewalk / 2);
      const double x = c.x() + lateral * std::sin(h0), y = c.y() - lateral * std::cos(h0);
      b.add(Shape::Box, Material::Diffuse, x, y, h0, Vec3(0, 0, kerb / 2 - 0.1),
            Vec3(len / 2 + 0.15, sidewalk / 2, kerb / 2 + 0.1), false);
    }
  }
  b.nextObject();

  // Along each straight edge: frame with x along the edge (counter-clockwise), outward = right.
  const double edge_len[4] = {s.length - 2 * rc, s.width - 2 * rc, s.length - 2 * rc, s.width - 2 * rc};
  double edge_start = 0;
  for (int e = 0; e < 4; ++e) {
    const double L = edge_len[e];
    double h;
    const Vec3 lane_point = loopPoint(s, edge_start, 0, &h);
    const Vec3 o = lane_point - s.lane_offset * Vec3(std::sin(h), -std::cos(h), 0);
    const Eigen::Vector2d along(std::cos(h), std::sin(h)), out(std::sin(h), -std::cos(h));
    auto at = [&](double u, double lateral) -> Eigen::Vector2d {
      return Eigen::Vector2d(o.x(), o.y()) + u * along + lateral * out;
    };
    const double inner_room = (e % 2 == 0 ? s.width : s.length) / 2 - half_road - sidewalk - 1.0;
    for (int side = -1; side <= 1; side += 2) { // +1: outside the block, -1: inside
      const double front = half_road + sidewalk;
      const double facing = side > 0 ? h + kPi : h; // buildings' and poles' local -y points at the road
      // Parked cars along this kerb.
      for (double u = rng.uniform(1, 6); u < L - 3; u += rng.uniform(5.0, 10.0))
        if (rng.bernoulli(park_density)) {
          const Eigen::Vector2d q = at(u, side * (half_road - 1.1));
          car(b, rng, q.x(), q.y(), h + (rng.bernoulli(0.8) ? 0.0 : kPi) + rng.uniform(-0.05, 0.05));
          ++s.parked_cars;
        }
      // Poles and trees on the sidewalk.
      for (double u = rng.uniform(2, 15); u < L - 1; u += rng.uniform(15, 35)) {
        const Eigen::Vector2d q = at(u, side * (half_road + 0.45));
        pole(b, rng, q.x(), q.y(), facing);
        ++s.poles;
      }
      if (tree_density > 0)
        for (double u = rng.uniform(3, 10); u < L - 2; u += rng.uniform(7, 14))
          if (rng.bernoulli(tree_density)) {
            const Eigen::Vector2d q = at(u, side * (front - 0.9));
            tree(b, rng, q.x(), q.y());
            ++s.trees;
          }
      // Buildings, with yards between some of them.
      double u = rng.uniform(0, 4);
      while (u < L - 5) {
        double width = std::min(rng.uniform(8, 28), L - u);
        if (width < 5)
          break;
        const double setback = rng.bernoulli(0.45) ? 0.0 : rng.uniform(0.5, 6.0);
        double depth = rng.uniform(8, 18);
        if (side < 0)
          depth = std::min(depth, inner_room - setback);
        const double height = rng.uniform(4, 24);
        if (depth > 3) {
          // The building's frame origin sits at the middle of its facade.
          const Eigen::Vector2d q = at(u + width / 2, side * (front + setback));
          building(b, rng, q.x(), q.y(), facing, width, depth, height);
          ++s.buildings;
          if (setback > 2.5 && rng.bernoulli(0.5)) { // front garden hedge
            const Eigen::Vector2d g = at(u + width / 2, side * (front + 0.5));
            b.add(Shape::Box, Material::Foliage, g.x(), g.y(), h, Vec3(0, 0, 0.5),
                  Vec3(width / 2 - 0.5, 0.4, rng.uniform(0.4, 0.9)), true);
            b.nextObject();
          }
        }
        u += width;
        if (rng.bernoulli(0.35)) { // a yard: hedge or fence, perhaps a tree or a parked car
          const double gap = rng.uniform(4, 14);
          const Eigen::Vector2d g = at(u + gap / 2, side * (front + 0.5));
          if (rng.bernoulli(0.5))
            b.add(Shape::Box, Material::Foliage, g.x(), g.y(), h, Vec3(0, 0, 0.6),
                  Vec3(gap / 2, 0.45, rng.uniform(0.5, 0.9)), true);
          else
            b.add(Shape::Box, Material::Diffuse, g.x(), g.y(), h, Vec3(0, 0, 0.7),
                  Vec3(gap / 2, 0.03, rng.uniform(0.5, 0.9)), true);
          b.nextObject();
          if (rng.bernoulli(0.5)) {
            const Eigen::Vector2d t = at(u + gap / 2, side * (front + rng.uniform(3, 7)));
            tree(b, rng, t.x(), t.y());
            ++s.trees;
          } else if (rng.bernoulli(0.5)) {
            const Eigen::Vector2d t = at(u + gap / 2, side * (front + rng.uniform(4, 7)));
            car(b, rng, t.x(), t.y(), h + kPi / 2 + rng.uniform(-0.2, 0.2));
            ++s.parked_cars;
          }
          u += gap;
        } else {
          u += rng.uniform(0, 0.4);
        }
      }
      if (side > 0) // a second row far behind: long-range returns
        for (double v = rng.uniform(-10, 10); v < L + 10; v += rng.uniform(20, 45)) {
          const Eigen::Vector2d q = at(v, front + rng.uniform(25, 50));
          building(b, rng, q.x(), q.y(), facing, rng.uniform(15, 35), 15, rng.uniform(8, 30));
          ++s.buildings;
        }
    }
    edge_start += L + kPi * rc / 2;
  }
  // Moving cars: lane 0 drives counter-clockwise, lane 1 clockwise.
  for (int k = 0; k < p.moving_cars; ++k) {
    MovingCar m;
    m.lane = rng.uniform() < 0.5 ? 0 : 1;
    m.start = rng.uniform(0, total);
    m.speed = (m.lane == 0 ? 1 : -1) * rng.uniform(3, 12);
    m.size = Vec3(rng.uniform(3.9, 4.9), rng.uniform(1.7, 1.9), rng.uniform(1.3, 1.7));
    s.moving.push_back(m);
  }
  s.scene.num_objects = 0;
  return s;
}

std::vector<DriveScan> planDrive(const Street& s, const StreetScanParams& p, std::uint64_t seed, int index)
{
  Rng rng(hashKey(seed, kStreetDomain, 0xD217E, static_cast<std::uint64_t>(index)));
  const double total = loopLength(s);
  const double start = rng.uniform(0, total);
  std::vector<DriveScan> scans;
  double t0 = 0;
  for (int lap = 0; lap < 2; ++lap) {
    const double speed = rng.uniform(p.min_speed, p.max_speed);
    const double moving = std::max(speed, 0.5); // a scan sequence needs the car to move
    for (double a = 0; a < total - 1e-6; a += p.scan_spacing) {
      DriveScan d;
      d.lap = lap;
      d.arc = start + (lap == 0 ? a : -a); // the second lap runs backwards along the loop
      d.speed = speed;
      d.time = t0 + a / moving - p.lidar.period / 2;
      d.pose = Eigen::Matrix4d::Identity();
      scans.push_back(d);
    }
    t0 += total / moving + kUTurnSeconds;
  }
  for (DriveScan& d : scans)
    d.pose = drivePose(s, p, d, d.time + p.lidar.period / 2);
  return scans;
}

Eigen::Matrix4d drivePose(const Street& s, const StreetScanParams& p, const DriveScan& scan, double time)
{
  const double dt = time - (scan.time + p.lidar.period / 2);
  const double arc = scan.arc + (scan.lap == 0 ? 1 : -1) * scan.speed * dt;
  double h;
  const Vec3 q = loopPoint(s, arc, scan.lap, &h);
  if (scan.lap == 1)
    h += kPi;
  const Mat3 tilt = groundTilt(s.slope_x, s.slope_y);
  Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
  P.topLeftCorner<3, 3>() = tilt * rotZ(h);
  P.topRightCorner<3, 1>() = q + tilt * Vec3(0, 0, p.sensor_height);
  return P;
}

namespace {

/// Renders scan `idx` of block `k`'s drive: the static street plus the moving cars where they are
/// at mid-sweep, swept by the LiDAR along the drive (motion distortion included).
Fragment renderDriveScan(const Street& street, const StreetScanParams& p, const LidarParams& lidar, const DriveScan& ds,
                         std::uint64_t seed, int k, int idx)
{
  Scene scene = street.scene;
  const Vec3 ego = ds.pose.topRightCorner<3, 1>();
  const double t_mid = ds.time + p.lidar.period / 2;
  const Mat3 tilt = groundTilt(street.slope_x, street.slope_y);
  for (const MovingCar& m : street.moving) {
    double h;
    const Vec3 q = loopPoint(street, m.start + m.speed * t_mid, m.lane, &h);
    if ((q - ego).head<2>().norm() < 8)
      continue; // it would share the road with the ego car here
    Primitive body;
    body.shape = Shape::Box;
    body.center = q + tilt * Vec3(0, 0, 0.3 + m.size.z() / 2);
    body.rotation = tilt * rotZ(h + (m.speed < 0 ? kPi : 0));
    body.half_size = Vec3(m.size.x() / 2, m.size.y() / 2, m.size.z() / 2);
    body.object_id = -2;
    scene.primitives.push_back(body);
  }
  scene.build();
  const LidarScan scan = scanLidar(
      scene, [&](double t) { return drivePose(street, p, ds, ds.time + t); }, p.lidar, lidar,
      hashKey(seed, kStreetDomain, static_cast<std::uint64_t>(k), static_cast<std::uint64_t>(idx)));
  Fragment f;
  f.scene = k;
  f.index = idx;
  f.pose = ds.pose;
  f.frame_poses = {ds.pose};
  f.points = scan.points;
  f.valid_fraction = scan.rays ? static_cast<double>(scan.points.size()) / scan.rays : 0.0;
  f.start_kind = ds.lap == 0 ? "lap0" : "lap1";
  return f;
}

/// One physical sensor per dataset: its calibration errors are drawn from the dataset's seed.
LidarParams datasetLidar(const StreetScanParams& p, std::uint64_t seed)
{
  LidarParams lidar = p.lidar_params;
  lidar.noise = lidar.noise && p.noise;
  lidar.dropout = lidar.dropout && p.noise;
  lidar.sensor_seed = hashKey(p.lidar_params.sensor_seed, seed, kStreetDomain);
  return lidar;
}

} // namespace

StreetScanDataset generateStreetScans(const StreetScanParams& p, std::uint64_t seed, const ProgressCallback& progress)
{
  const std::string problem = validate(p);
  if (!problem.empty())
    throw std::invalid_argument("StreetScanParams: " + problem);
  ScopedOmpThreads scoped(p.threads);
  StreetScanDataset d;
  auto t0 = std::chrono::steady_clock::now();
  d.streets.resize(p.num_streets);
  std::vector<std::vector<DriveScan>> drives(p.num_streets);
  for (int k = 0; k < p.num_streets; ++k) {
    d.streets[k] = makeStreet(p, seed, k);
    drives[k] = planDrive(d.streets[k], p, seed, k);
    report(progress, "streets", static_cast<std::size_t>(k + 1), static_cast<std::size_t>(p.num_streets));
  }
  d.seconds_streets = secondsSince(t0);

  // Candidate pairs by distance bin and kind (same lap or a revisit).
  t0 = std::chrono::steady_clock::now();
  const int bins = std::max(1, static_cast<int>(std::ceil((p.max_distance - p.min_distance) / p.bin_width - 1e-9)));
  for (int k = 0; k <= bins; ++k)
    d.bin_edges.push_back(std::min(p.max_distance, p.min_distance + k * p.bin_width));
  struct Candidate {
    int street, a, b;
    double distance;
  };
  std::vector<std::vector<Candidate>> cand[2];
  cand[0].resize(bins);
  cand[1].resize(bins);
  d.candidates_per_bin.assign(bins, 0);
  for (int k = 0; k < p.num_streets; ++k) {
    const auto& scans = drives[k];
    for (std::size_t i = 0; i < scans.size(); ++i)
      for (std::size_t j = i + 1; j < scans.size(); ++j) {
        const double dist = (scans[i].pose.topRightCorner<3, 1>() - scans[j].pose.topRightCorner<3, 1>()).norm();
        if (dist < p.min_distance || dist > p.max_distance)
          continue;
        const int bin = std::min(bins - 1, static_cast<int>((dist - p.min_distance) / p.bin_width));
        const int kind = scans[i].lap != scans[j].lap ? 1 : 0;
        cand[kind][bin].push_back({k, static_cast<int>(i), static_cast<int>(j), dist});
        ++d.candidates_per_bin[bin];
      }
  }
  Rng pick(hashKey(seed, kStreetDomain, 0xFA125));
  struct Chosen {
    Candidate c;
    bool revisit;
  };
  std::vector<Chosen> chosen;
  d.pairs_per_bin.assign(bins, 0);
  for (int bin = 0; bin < bins; ++bin) {
    const int want = p.num_pairs / bins + (bin < p.num_pairs % bins ? 1 : 0);
    int want_revisit = static_cast<int>(std::lround(p.revisit_share * want));
    for (auto& pool : {&cand[0][bin], &cand[1][bin]}) // partial Fisher-Yates: a deterministic sample
      for (std::size_t i = 0; i < pool->size(); ++i)
        std::swap((*pool)[i],
                  (*pool)[i + static_cast<std::size_t>(pick.uniformInt(0, static_cast<int>(pool->size() - 1 - i)))]);
    want_revisit = std::min<int>(want_revisit, static_cast<int>(cand[1][bin].size()));
    const int want_seq = std::min<int>(want - want_revisit, static_cast<int>(cand[0][bin].size()));
    want_revisit = std::min<int>(want - want_seq, static_cast<int>(cand[1][bin].size()));
    for (int i = 0; i < want_seq; ++i)
      chosen.push_back({cand[0][bin][i], false});
    for (int i = 0; i < want_revisit; ++i)
      chosen.push_back({cand[1][bin][i], true});
    d.pairs_per_bin[bin] = want_seq + want_revisit;
    if (want_seq + want_revisit < want) {
      std::ostringstream w;
      w << "distance bin [" << d.bin_edges[bin] << ", " << d.bin_edges[bin + 1] << ") m: " << want_seq + want_revisit
        << " of " << want << " pairs (not enough candidates)";
      d.warnings.push_back(w.str());
    }
  }

  // Render each scan that a pair uses, once.
  std::map<std::pair<int, int>, int> scan_of;
  std::vector<std::pair<int, int>> jobs;
  for (const Chosen& c : chosen)
    for (int idx : {c.c.a, c.c.b})
      if (scan_of.emplace(std::make_pair(c.c.street, idx), static_cast<int>(jobs.size())).second)
        jobs.push_back({c.c.street, idx});
  d.scans.resize(jobs.size());
  const LidarParams lidar = datasetLidar(p, seed);
  auto t1 = std::chrono::steady_clock::now();
  runTasks(
      jobs.size(),
      [&](std::size_t j) {
        const int k = jobs[j].first, idx = jobs[j].second;
        d.scans[j] = renderDriveScan(d.streets[k], p, lidar, drives[k][idx], seed, k, idx);
      },
      progress, "scans");
  d.seconds_scans = secondsSince(t1);

  t1 = std::chrono::steady_clock::now();
  d.pairs.resize(chosen.size());
  d.distances.resize(chosen.size());
  d.revisit.resize(chosen.size());
  Rng order(hashKey(seed, kStreetDomain, 0x0DE2));
  std::vector<int> swap(chosen.size());
  for (std::size_t i = 0; i < chosen.size(); ++i)
    swap[i] = order.bernoulli(0.5) ? 1 : 0;
  runTasks(chosen.size(), [&](std::size_t i) {
    const Chosen& c = chosen[i];
    int src = scan_of.at({c.c.street, c.c.a}), tgt = scan_of.at({c.c.street, c.c.b});
    if (swap[i])
      std::swap(src, tgt);
    FragmentPair& fp = d.pairs[i];
    fp.source = src;
    fp.target = tgt;
    fp.transform = relativeTransform(d.scans[src], d.scans[tgt]);
    const PointGrid grid(d.scans[tgt].points, p.overlap_threshold);
    fp.overlap = computeOverlap(d.scans[src].points, grid, fp.transform, p.overlap_threshold, 4);
    d.distances[i] = c.c.distance;
    d.revisit[i] = c.revisit ? 1 : 0;
  });
  d.seconds_pairs = secondsSince(t0) - d.seconds_scans;
  return d;
}

std::string validate(const StreetDriveParams& p)
{
  StreetScanParams base = p.base;
  base.num_streets = 1;
  std::string e = validate(base);
  auto add = [&](const char* problem) { e += (e.empty() ? "" : "; ") + std::string(problem); };
  if (!(p.pair_max_distance > 0))
    add("pair_max_distance must be > 0");
  if (!(p.odometry_translation_noise >= 0 && p.odometry_translation_noise < 1))
    add("odometry_translation_noise must be in [0, 1)");
  if (!(p.odometry_rotation_noise_deg >= 0 && p.odometry_rotation_noise_deg < 10))
    add("odometry_rotation_noise_deg must be in [0, 10)");
  return e;
}

StreetDrive generateStreetDrive(const StreetDriveParams& params, std::uint64_t seed, int block,
                                const ProgressCallback& progress)
{
  const std::string problem = validate(params);
  if (!problem.empty())
    throw std::invalid_argument("StreetDriveParams: " + problem);
  if (block < 0)
    throw std::invalid_argument("generateStreetDrive: block must be >= 0");
  const StreetScanParams& p = params.base;
  ScopedOmpThreads scoped(p.threads);
  StreetDrive d;
  d.street = makeStreet(p, seed, block);
  const std::vector<DriveScan> drive = planDrive(d.street, p, seed, block);
  const LidarParams lidar = datasetLidar(p, seed);

  auto t0 = std::chrono::steady_clock::now();
  d.scans.resize(drive.size());
  runTasks(
      drive.size(),
      [&](std::size_t k) {
        d.scans[k] = renderDriveScan(d.street, p, lidar, drive[k], seed, block, static_cast<int>(k));
      },
      progress, "scans");
  d.seconds_scans = secondsSince(t0);

  // Odometry: each step's true motion times an error drawn for that step alone.
  Rng rng(hashKey(seed, kStreetDomain, 0x0D0, static_cast<std::uint64_t>(block)));
  constexpr double kDeg = kPi / 180;
  for (std::size_t k = 0; k + 1 < d.scans.size(); ++k) {
    const Eigen::Matrix4d truth = relativeTransform(d.scans[k + 1], d.scans[k]);
    const double step = truth.topRightCorner<3, 1>().norm();
    d.length += step;
    const double sigma_t = params.odometry_translation_noise * step;
    const double sigma_yaw = params.odometry_rotation_noise_deg * kDeg * step;
    Eigen::Matrix4d error = Eigen::Matrix4d::Identity();
    const double yaw = rng.normal(0, sigma_yaw), roll = rng.normal(0, sigma_yaw / 5),
                 pitch = rng.normal(0, sigma_yaw / 5);
    error.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
                                   Eigen::AngleAxisd(roll, Vec3::UnitX()))
                                      .toRotationMatrix();
    for (int a = 0; a < 3; ++a)
      error(a, 3) = rng.normal(0, sigma_t);
    d.odometry.push_back(truth * error);
  }

  // Ground-truth pairs: every two keyframes within pair_max_distance.
  t0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < drive.size(); ++i)
    for (std::size_t j = i + 1; j < drive.size(); ++j)
      if ((drive[i].pose.topRightCorner<3, 1>() - drive[j].pose.topRightCorner<3, 1>()).norm() <=
          params.pair_max_distance) {
        FragmentPair fp;
        fp.target = static_cast<int>(i);
        fp.source = static_cast<int>(j);
        fp.transform = relativeTransform(d.scans[j], d.scans[i]);
        d.pairs.push_back(fp);
        d.revisit.push_back(drive[i].lap != drive[j].lap ? 1 : 0);
      }
  std::vector<std::unique_ptr<PointGrid>> grids(d.scans.size());
  runTasks(d.scans.size(),
           [&](std::size_t k) { grids[k] = std::make_unique<PointGrid>(d.scans[k].points, p.overlap_threshold); });
  runTasks(
      d.pairs.size(),
      [&](std::size_t e) {
        FragmentPair& fp = d.pairs[e];
        fp.overlap = computeOverlap(d.scans[static_cast<std::size_t>(fp.source)].points,
                                    *grids[static_cast<std::size_t>(fp.target)], fp.transform, p.overlap_threshold, 4);
      },
      progress, "pairs");
  d.seconds_pairs = secondsSince(t0);
  return d;
}

} // namespace synth
} // namespace pcl_dgr
