// Synthetic object scans: statue-like compounds of primitives, a ring of single-view range
// scans around each, view pairs with controlled overlap; built at sensor scale, output at object
// scale (see object_scan.h and docs/synthetic_data.md, "Object scans").
#include <pcl_dgr/omp_threads.h>
#include <pcl_dgr/synth/parallel.h>
#include "progress.h"

#include <pcl_dgr/synth/fusion.h>
#include <pcl_dgr/synth/object_scan.h>
#include <pcl_dgr/synth/overlap.h>
#include <pcl_dgr/synth/random.h>
#include <pcl_dgr/synth/trajectory.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <unordered_set>

namespace pcl_dgr {
namespace synth {

namespace {

using detail::report;
using detail::secondsSince;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr std::uint64_t kObjectDomain = 0x0B1EC75CA7ull; // keeps object streams apart from the rooms'
constexpr std::uint64_t kClutterDomain = 0xC1077E5ull;   // the clutter's objects and cameras


/// The cell of side 1 / inv holding x, as one key (21 bits per axis: an object's views span far less).
std::uint64_t cellOf(const Eigen::Vector3f& x, double inv)
{
  const auto axis = [&](float v) {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v * inv)) + (1 << 20)) & 0x1FFFFFull;
  };
  return axis(x.x()) << 42 | axis(x.y()) << 21 | axis(x.z());
}

/// Uniformly distributed unit vector (explicit, from two uniforms).
Vec3 randomDirection(Rng& rng)
{
  const double z = rng.uniform(-1.0, 1.0), a = rng.uniform(0.0, 2 * kPi);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return Vec3(r * std::cos(a), r * std::sin(a), z);
}

/// Rotation whose local z axis is `dir`, twisted by `twist` about it.
Mat3 frameAlong(const Vec3& dir, double twist)
{
  const Vec3 z = dir.normalized();
  const Vec3 helper = std::abs(z.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX();
  const Vec3 x = helper.cross(z).normalized();
  Mat3 r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return r * Eigen::AngleAxisd(twist, Vec3::UnitZ()).toRotationMatrix();
}

/// Small random rotation (angle up to max_rad about a random axis).
Mat3 randomTilt(Rng& rng, double max_rad)
{
  const Vec3 axis = randomDirection(rng);
  return Eigen::AngleAxisd(rng.uniform(0.0, max_rad), axis).toRotationMatrix();
}

Primitive prim(Shape s, const Vec3& c, const Vec3& h, const Mat3& r)
{
  Primitive p;
  p.shape = s;
  p.center = c;
  p.half_size = h;
  p.rotation = r;
  p.object_id = 0;
  return p;
}

/// Distance from the centre of `p` to its surface along the world direction `dir` (unit): where
/// a part attached in that direction meets the solid (all three solids are convex).
double exitDistance(const Primitive& p, const Vec3& dir)
{
  const Vec3 d = p.rotation.transpose() * dir;
  const Vec3& h = p.half_size;
  switch (p.shape) {
  case Shape::Ellipsoid: return 1.0 / d.cwiseQuotient(h).norm();
  case Shape::Cylinder: {
    const double radial = std::hypot(d.x(), d.y());
    double t = std::numeric_limits<double>::infinity();
    if (radial > 1e-12)
      t = h.x() / radial;
    if (std::abs(d.z()) > 1e-12)
      t = std::min(t, h.z() / std::abs(d.z()));
    return t;
  }
  default: {
    double t = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a)
      if (std::abs(d[a]) > 1e-12)
        t = std::min(t, h[a] / std::abs(d[a]));
    return t;
  }
  }
}

/// Tight world bounding box of a solid (the generic Primitive::bounds() is conservative for
/// rotated ellipsoids and cylinders, which would make the drawn size inexact).
Eigen::AlignedBox3d tightBounds(const Primitive& p)
{
  Vec3 e;
  const Mat3& R = p.rotation;
  const Vec3& h = p.half_size;
  for (int i = 0; i < 3; ++i) {
    if (p.shape == Shape::Ellipsoid)
      e[i] = std::sqrt(std::pow(R(i, 0) * h.x(), 2) + std::pow(R(i, 1) * h.y(), 2) + std::pow(R(i, 2) * h.z(), 2));
    else if (p.shape == Shape::Cylinder)
      e[i] = std::abs(R(i, 2)) * h.z() + h.x() * std::sqrt(std::max(0.0, 1.0 - R(i, 2) * R(i, 2)));
    else
      e[i] = std::abs(R(i, 0)) * h.x() + std::abs(R(i, 1)) * h.y() + std::abs(R(i, 2)) * h.z();
  }
  return Eigen::AlignedBox3d(p.center - e, p.center + e);
}

/// A part of half length `half_len` along its local z, attached to `base` in direction `dir`:
/// its inner end sinks `sink` (share of its length) into the base, so the compound is one
/// connected solid. The sink is capped so that the inner end stays between the base's centre and
/// its surface (inside the convex base).
Primitive attach(const Primitive& base, const Vec3& dir, Shape shape, double radius_x, double radius_y, double half_len,
                 double sink, double twist)
{
  const Vec3 d = dir.normalized();
  const double t = exitDistance(base, d);
  const double depth = std::min(sink * 2 * half_len, 0.8 * t);
  const Vec3 c = base.center + d * (t + half_len - depth);
  Vec3 h(radius_x, radius_y, half_len);
  if (shape == Shape::Cylinder)
    h.y() = radius_x;
  return prim(shape, c, h, frameAlong(d, twist));
}

/// A direction biased sideways/upwards: z drawn in [zlo, zhi], azimuth uniform.
Vec3 directionWithZ(Rng& rng, double zlo, double zhi)
{
  const double z = rng.uniform(zlo, zhi), a = rng.uniform(0.0, 2 * kPi);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return Vec3(r * std::cos(a), r * std::sin(a), z);
}

Shape partShape(Rng& rng, double p_cyl, double p_box)
{
  const double u = rng.uniform();
  if (u < p_cyl)
    return Shape::Cylinder;
  if (u < p_cyl + p_box)
    return Shape::Box;
  return Shape::Ellipsoid;
}

/// Statue: a body (mostly an ellipsoid), a head on a short neck, limbs and protrusions, some of
/// them attached to earlier parts (ears on the head, a hand on an arm).
void buildStatue(Rng& rng, int target_parts, std::vector<Primitive>& out)
{
  const Shape body_shape = partShape(rng, 0.2, 0.2);
  const Vec3 body_h(rng.uniform(0.18, 0.32), rng.uniform(0.14, 0.26), rng.uniform(0.28, 0.45));
  Primitive body = prim(body_shape, Vec3::Zero(), body_h, randomTilt(rng, 12 * kDeg));
  if (body_shape == Shape::Cylinder)
    body.half_size.y() = body.half_size.x();
  out.push_back(body);
  // Head (with a neck in 60 % of the statues), leaning off the vertical.
  const Vec3 up = (Vec3::UnitZ() + 0.35 * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), 0)).normalized();
  Primitive anchor = body;
  if (rng.bernoulli(0.6)) {
    const double r = rng.uniform(0.05, 0.09);
    anchor = attach(body, up, Shape::Cylinder, r, r, rng.uniform(0.05, 0.1), 0.4, 0);
    out.push_back(anchor);
  }
  const double hr = rng.uniform(0.11, 0.19);
  const Primitive head = attach(anchor, up, Shape::Ellipsoid, hr * rng.uniform(0.8, 1.2), hr * rng.uniform(0.8, 1.1),
                                hr * rng.uniform(0.9, 1.4), 0.3, rng.uniform(0, 2 * kPi));
  out.push_back(head);
  const std::size_t head_index = out.size() - 1;
  while (static_cast<int>(out.size()) < target_parts) {
    const double u = rng.uniform();
    if (u < 0.2) { // ear, horn or nose on the head
      const Primitive& h = out[head_index];
      const double r = rng.uniform(0.02, 0.05);
      out.push_back(attach(h, directionWithZ(rng, -0.2, 0.9), partShape(rng, 0.3, 0.2), r, r * rng.uniform(0.4, 1.0),
                           rng.uniform(0.04, 0.1), 0.35, rng.uniform(0, 2 * kPi)));
    } else if (u < 0.75) { // limb, sometimes with a hand/foot at its end
      const double r = rng.uniform(0.035, 0.08);
      const Primitive limb = attach(body, directionWithZ(rng, -0.8, 0.4), partShape(rng, 0.5, 0.1), r,
                                    r * rng.uniform(0.7, 1.0), rng.uniform(0.1, 0.26), 0.3, rng.uniform(0, 2 * kPi));
      out.push_back(limb);
      if (static_cast<int>(out.size()) < target_parts && rng.bernoulli(0.35)) {
        const Vec3 along = limb.rotation.col(2);
        const Vec3 bend = (along + 0.6 * randomDirection(rng)).normalized();
        const double rr = rng.uniform(0.04, 0.07);
        out.push_back(attach(limb, bend, partShape(rng, 0.2, 0.4), rr, rr * rng.uniform(0.6, 1.0),
                             rng.uniform(0.04, 0.09), 0.4, rng.uniform(0, 2 * kPi)));
      }
    } else { // flat or round protrusion (a shield, a tail, a pack)
      const double r = rng.uniform(0.05, 0.14);
      out.push_back(attach(body, directionWithZ(rng, -0.5, 0.6), partShape(rng, 0.2, 0.5), r, r * rng.uniform(0.5, 1.0),
                           rng.uniform(0.03, 0.12), 0.5, rng.uniform(0, 2 * kPi)));
    }
  }
}

/// Vessel: a vase, jug or mug: a round body (cylinder or belly), a neck and lip, a handle of
/// three boxes on one side, sometimes a spout, and knobs.
void buildVessel(Rng& rng, int target_parts, std::vector<Primitive>& out)
{
  const double R = rng.uniform(0.16, 0.28), hz = rng.uniform(0.2, 0.42);
  const bool belly = rng.bernoulli(0.5);
  out.push_back(prim(belly ? Shape::Ellipsoid : Shape::Cylinder, Vec3::Zero(),
                     belly ? Vec3(R, R * rng.uniform(0.85, 1.0), hz) : Vec3(R, R, hz), Mat3::Identity()));
  const Primitive body = out.front();
  // Neck and lip on top.
  const double rn = R * rng.uniform(0.35, 0.7);
  const Primitive neck = attach(body, Vec3::UnitZ(), Shape::Cylinder, rn, rn, rng.uniform(0.05, 0.14), 0.3, 0);
  out.push_back(neck);
  const double rl = rn * rng.uniform(1.1, 1.4);
  out.push_back(attach(neck, Vec3::UnitZ(), Shape::Cylinder, rl, rl, rng.uniform(0.012, 0.03), 0.5, 0));
  // Handle: two arms out of the body and a bar joining them (a flat loop), at azimuth a.
  const double a = rng.uniform(0, 2 * kPi);
  const Vec3 side(std::cos(a), std::sin(a), 0);
  const double reach = rng.uniform(0.08, 0.16), t = rng.uniform(0.015, 0.03), w = rng.uniform(0.02, 0.04);
  const double z_hi = hz * rng.uniform(0.3, 0.6), z_lo = -hz * rng.uniform(0.1, 0.5);
  const Mat3 rot = Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix();
  auto surfaceAt = [&](double z) { // body surface distance from the axis at height z
    if (!belly)
      return R;
    return R * std::sqrt(std::max(0.05, 1.0 - (z / hz) * (z / hz)));
  };
  for (double z : {z_hi, z_lo}) {
    const double s = surfaceAt(z);
    out.push_back(prim(Shape::Box, side * (s + reach / 2 - t) + Vec3(0, 0, z), Vec3(reach / 2 + t, w, t), rot));
  }
  const double outer = std::max(surfaceAt(z_hi), surfaceAt(z_lo)) + reach - t;
  out.push_back(
      prim(Shape::Box, side * outer + Vec3(0, 0, 0.5 * (z_hi + z_lo)), Vec3(t, w, 0.5 * (z_hi - z_lo) + t), rot));
  // Spout on the other side (half of them), then knobs/bands until the part count.
  if (rng.bernoulli(0.5) && static_cast<int>(out.size()) < target_parts) {
    const Vec3 d = (-side * std::cos(0.6) + Vec3::UnitZ() * std::sin(0.6)).normalized();
    const double rs = rng.uniform(0.025, 0.05);
    out.push_back(
        attach(body, (d + Vec3(0, 0, 0.3)).normalized(), Shape::Cylinder, rs, rs, rng.uniform(0.06, 0.12), 0.4, 0));
  }
  while (static_cast<int>(out.size()) < target_parts) {
    const double r = rng.uniform(0.02, 0.06);
    out.push_back(attach(body, directionWithZ(rng, -0.6, 0.7), partShape(rng, 0.3, 0.3), r, r * rng.uniform(0.5, 1.0),
                         rng.uniform(0.015, 0.05), 0.5, rng.uniform(0, 2 * kPi)));
  }
}

/// Gadget: a box body with flat faces, a smaller box on top (offset), cylinders (knobs, a
/// barrel, buttons) and ellipsoid grips: mostly flat with curved details.
void buildGadget(Rng& rng, int target_parts, std::vector<Primitive>& out)
{
  const Vec3 h(rng.uniform(0.2, 0.38), rng.uniform(0.12, 0.25), rng.uniform(0.1, 0.26));
  out.push_back(
      prim(Shape::Box, Vec3::Zero(), h, Eigen::AngleAxisd(rng.uniform(-0.1, 0.1), Vec3::UnitZ()).toRotationMatrix()));
  const Primitive body = out.front();
  const Vec3 top_h(h.x() * rng.uniform(0.3, 0.6), h.y() * rng.uniform(0.4, 0.8), rng.uniform(0.04, 0.12));
  const Vec3 offset(rng.uniform(-1, 1) * (h.x() - top_h.x()), rng.uniform(-1, 1) * (h.y() - top_h.y()), 0);
  out.push_back(prim(Shape::Box, body.center + body.rotation * (offset + Vec3(0, 0, h.z() + top_h.z() * 0.8)), top_h,
                     body.rotation));
  while (static_cast<int>(out.size()) < target_parts) {
    const double u = rng.uniform();
    const double r = rng.uniform(0.025, 0.08);
    if (u < 0.5) // knob or barrel on a face
      out.push_back(
          attach(body, directionWithZ(rng, -0.3, 0.8), Shape::Cylinder, r, r, rng.uniform(0.02, 0.15), 0.4, 0));
    else if (u < 0.8) // grip
      out.push_back(attach(body, directionWithZ(rng, -0.6, 0.3), Shape::Ellipsoid, r, r * rng.uniform(0.6, 1.0),
                           rng.uniform(0.06, 0.15), 0.4, rng.uniform(0, 2 * kPi)));
    else // a part on the top box
      out.push_back(attach(out[1], directionWithZ(rng, 0.2, 1.0), partShape(rng, 0.5, 0.3), r * 0.7, r * 0.6,
                           rng.uniform(0.02, 0.08), 0.4, rng.uniform(0, 2 * kPi)));
  }
}

Eigen::AlignedBox3d compoundBounds(const std::vector<Primitive>& prims)
{
  Eigen::AlignedBox3d b;
  for (const Primitive& p : prims)
    b.extend(tightBounds(p));
  return b;
}

/// Exact nearest-neighbour distance of points[i] to the other points, over the x-sorted order.
float nearestOther(const std::vector<Eigen::Vector3f>& pts, const std::vector<std::uint32_t>& order, std::size_t rank)
{
  const Eigen::Vector3f& q = pts[order[rank]];
  float best = std::numeric_limits<float>::infinity();
  for (std::size_t j = rank + 1; j < order.size(); ++j) {
    const Eigen::Vector3f& p = pts[order[j]];
    const float dx = p.x() - q.x();
    if (dx * dx >= best)
      break;
    best = std::min(best, (p - q).squaredNorm());
  }
  for (std::size_t j = rank; j-- > 0;) {
    const Eigen::Vector3f& p = pts[order[j]];
    const float dx = q.x() - p.x();
    if (dx * dx >= best)
      break;
    best = std::min(best, (p - q).squaredNorm());
  }
  return std::sqrt(best);
}

} // namespace

std::string validate(const ObjectScanParams& p)
{
  std::ostringstream e;
  if (p.num_objects < 1)
    e << "num_objects must be >= 1; ";
  if (p.views_per_object < 2 || p.views_per_object > 360)
    e << "views_per_object must be in [2, 360]; ";
  if (!(p.min_elevation_deg >= -80 && p.max_elevation_deg <= 80 && p.min_elevation_deg <= p.max_elevation_deg))
    e << "need -80 <= min_elevation_deg <= max_elevation_deg <= 80; ";
  if (!(p.min_fill > 0.05 && p.max_fill <= 1.5 && p.min_fill <= p.max_fill))
    e << "need 0.05 < min_fill <= max_fill <= 1.5; ";
  if (!(p.min_size > 0 && p.min_size <= p.max_size && p.max_size <= 100))
    e << "need 0 < min_size <= max_size <= 100 m; ";
  if (!(p.build_size >= 0.1 && p.build_size <= 2.0))
    e << "build_size must be in [0.1, 2] m; ";
  detail::checkPairSampling(e, p.num_pairs, p.min_overlap, p.max_overlap, p.bin_width);
  if (!(p.overlap_threshold_spacings > 0))
    e << "overlap_threshold_spacings must be > 0; ";
  if (p.frames_per_view < 1 || p.frames_per_view > 16)
    e << "frames_per_view must be in [1, 16]; ";
  if (!(p.frame_jitter >= 0))
    e << "frame_jitter must be >= 0; ";
  if (p.frames_per_view > 1 && !(p.fusion_voxel >= 1e-4 && p.fusion_voxel <= 0.05))
    e << "fusion_voxel must be in [1e-4, 0.05] m; ";
  if (p.camera.width < 8 || p.camera.height < 8 || !(p.camera.fx > 0) || !(p.camera.fy > 0))
    e << "bad camera intrinsics; ";
  if (p.threads < 0)
    e << "threads must be >= 0; ";
  if (!(p.min_noise_scale >= 0 && p.min_noise_scale <= p.max_noise_scale && p.max_noise_scale <= 10))
    e << "need 0 <= min_noise_scale <= max_noise_scale <= 10; ";
  if (!(p.min_relief >= 0 && p.min_relief <= p.max_relief && p.max_relief <= 500))
    e << "need 0 <= min_relief <= max_relief <= 500; ";
  if (p.clutter_objects < 0 || p.clutter_objects > 16)
    e << "clutter_objects must be in [0, 16]; ";
  if (p.model_views < 1 || p.model_views > p.views_per_object)
    e << "model_views must be in [1, views_per_object]; ";
  if (!(p.min_pullback >= 1 && p.min_pullback <= p.max_pullback && p.max_pullback <= 5))
    e << "need 1 <= min_pullback <= max_pullback <= 5; ";
  std::string s = e.str();
  if (s.size() >= 2)
    s.resize(s.size() - 2);
  return s;
}

/// The Kinect model with its noise scaled: object scanners (desktop structured light, laser
/// triangulation) measure a statue several times more precisely, relative to its size, than a
/// Kinect measures a room.
SensorParams objectSensor(const SensorParams& base, double noise_scale)
{
  SensorParams s = base;
  s.sigma_a *= noise_scale;
  s.sigma_b *= noise_scale;
  s.sigma_angle *= noise_scale;
  s.lateral_sigma_px *= noise_scale;
  s.static_distortion_px *= noise_scale;
  return s;
}

ScannedObject makeObject(const ObjectScanParams& p, std::uint64_t seed, int index)
{
  Rng rng(hashKey(seed, kObjectDomain, static_cast<std::uint64_t>(index)));
  ScannedObject obj;
  // Size first, so that it does not depend on how many draws the shape takes.
  obj.size = std::exp(rng.uniform(std::log(p.min_size), std::log(p.max_size)));
  obj.scale = obj.size / p.build_size;
  obj.noise_scale = std::exp(rng.uniform(std::log(p.min_noise_scale), std::log(p.max_noise_scale)));
  const double kind = rng.uniform();
  const bool plinth = rng.bernoulli(0.5);
  const bool disc = !plinth && rng.bernoulli(0.3); // about 15 % stand on a thin turntable disc
  const int extra = plinth || disc ? 1 : 0;
  const int target = rng.uniformInt(5, 15) - extra;
  std::vector<Primitive> prims;
  if (kind < 0.55) {
    obj.kind = "statue";
    buildStatue(rng, target, prims);
  } else if (kind < 0.8) {
    obj.kind = "vessel";
    buildVessel(rng, target, prims);
  } else {
    obj.kind = "gadget";
    buildGadget(rng, target, prims);
  }
  obj.parts = static_cast<int>(prims.size()) + extra;
  Eigen::AlignedBox3d b = compoundBounds(prims);
  const Vec3 ext = b.sizes();
  // Relief: real statues curve at every scale, while a compound of a few quadrics is smooth
  // between its seams, and FPFH (5 working voxels, about a tenth of the object) then sees the
  // same sphere or cylinder patch everywhere. Small half-sunk ellipsoids on the parts give the
  // curvature detail at the scale the descriptors see.
  const int main_parts = static_cast<int>(prims.size());
  const int relief = rng.uniformInt(p.min_relief, p.max_relief);
  const double extent = ext.maxCoeff();
  for (int k = 0; k < relief; ++k) {
    const Primitive& base = prims[static_cast<std::size_t>(rng.uniformInt(0, main_parts - 1))];
    const double r = extent * rng.uniform(0.015, 0.06);
    prims.push_back(attach(base, randomDirection(rng), Shape::Ellipsoid, r, r * rng.uniform(0.5, 1.0),
                           r * rng.uniform(0.5, 1.2), 0.5, rng.uniform(0, 2 * kPi)));
  }
  obj.relief = relief;
  if (plinth) {
    // Under the body (prims[0]): its top sinks 1 cm into the body's lowest point.
    const Primitive& body = prims.front();
    const double bottom = body.center.z() - exitDistance(body, -Vec3::UnitZ());
    const double hh = rng.uniform(0.03, 0.09);
    const Vec3 c(body.center.x(), body.center.y(), bottom + 0.01 - hh);
    const double w = std::max(ext.x(), ext.y()) * rng.uniform(0.3, 0.45);
    if (rng.bernoulli(0.5))
      prims.push_back(prim(Shape::Cylinder, c, Vec3(w, w, hh), Mat3::Identity()));
    else
      prims.push_back(prim(Shape::Box, c, Vec3(w, w * rng.uniform(0.7, 1.0), hh),
                           Eigen::AngleAxisd(rng.uniform(0, kPi), Vec3::UnitZ()).toRotationMatrix()));
  } else if (disc) {
    const double hh = 0.008, r = 0.5 * std::max(ext.x(), ext.y()) * rng.uniform(0.9, 1.2);
    const Vec3 c(b.center().x(), b.center().y(), b.min().z() + 0.006 - hh);
    prims.push_back(prim(Shape::Cylinder, c, Vec3(r, r, hh), Mat3::Identity()));
  }
  obj.plinth = plinth || disc;
  // Normalise: largest extent = build_size, bounding box centred on the origin.
  b = compoundBounds(prims);
  const double k = p.build_size / b.sizes().maxCoeff();
  const Vec3 centre = b.center();
  for (Primitive& q : prims) {
    q.center = (q.center - centre) * k;
    q.half_size *= k;
  }
  obj.extent = compoundBounds(prims).sizes() * obj.scale;
  obj.scene.primitives = std::move(prims);
  obj.scene.num_objects = 1;
  obj.scene.index = index;
  obj.scene.room_size = Vec3::Constant(p.build_size);
  obj.scene.build();
  return obj;
}

Scene makeClutteredScene(const ScannedObject& object, const ObjectScanParams& p, std::uint64_t seed, int index)
{
  Rng rng(hashKey(seed, kClutterDomain, static_cast<std::uint64_t>(index)));
  Scene scene;
  scene.primitives = object.scene.primitives;
  const Eigen::AlignedBox3d own = compoundBounds(scene.primitives);
  const double table_top = own.min().z();
  // Other objects (their own seeds' shapes) shrunk and set down around it, facing anywhere.
  const double own_radius = 0.5 * std::max(own.sizes().x(), own.sizes().y());
  const double a0 = rng.uniform(0, 2 * kPi);
  for (int k = 0; k < p.clutter_objects; ++k) {
    const ScannedObject other = makeObject(p, hashKey(seed, kClutterDomain), index * 64 + k);
    const double s = rng.uniform(0.35, 0.8);
    const Eigen::AlignedBox3d ob = compoundBounds(other.scene.primitives);
    const double other_radius = 0.5 * s * std::max(ob.sizes().x(), ob.sizes().y());
    const double a = a0 + 2 * kPi * (k + rng.uniform(-0.3, 0.3)) / p.clutter_objects;
    const double r = own_radius + other_radius + p.build_size * rng.uniform(0.03, 0.5);
    const Mat3 yaw = Eigen::AngleAxisd(rng.uniform(0, 2 * kPi), Vec3::UnitZ()).toRotationMatrix();
    const Vec3 at(r * std::cos(a), r * std::sin(a), table_top - s * ob.min().z());
    for (Primitive q : other.scene.primitives) {
      q.center = yaw * (q.center * s) + at;
      q.half_size *= s;
      q.rotation = yaw * q.rotation;
      q.object_id = k + 1;
      scene.primitives.push_back(q);
    }
  }
  // The table: a slab under everything, wider than the clutter.
  const double half = p.build_size * rng.uniform(1.6, 2.4), thickness = 0.02;
  scene.primitives.push_back(prim(Shape::Box, Vec3(0, 0, table_top - thickness), Vec3(half, half, thickness),
                                  Eigen::AngleAxisd(rng.uniform(0, kPi), Vec3::UnitZ()).toRotationMatrix()));
  scene.num_objects = 1 + p.clutter_objects;
  scene.index = index;
  scene.room_size = Vec3::Constant(2 * half);
  scene.build();
  return scene;
}

std::vector<Eigen::Matrix4d> planObjectViews(const ScannedObject& object, const ObjectScanParams& p, std::uint64_t seed,
                                             int index)
{
  (void)object; // the object is centred and normalised: the ring depends on the parameters only
  Rng rng(hashKey(seed, kObjectDomain, static_cast<std::uint64_t>(index), 0x71E35));
  const double yaw0 = rng.uniform(0, 2 * kPi);
  std::vector<Eigen::Matrix4d> poses;
  for (int k = 0; k < p.views_per_object; ++k) {
    const double yaw = yaw0 + 2 * kPi * k / p.views_per_object;
    const double el = rng.uniform(p.min_elevation_deg, p.max_elevation_deg) * kDeg;
    const double fill = rng.uniform(p.min_fill, p.max_fill);
    const double dist = p.camera.fy * p.build_size / (fill * std::min(p.camera.width, p.camera.height));
    // Aim a little off the centre and roll slightly, as a hand-placed scanner would.
    const Vec3 target = 0.04 * p.build_size * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const Vec3 eye = target + dist * Vec3(std::cos(el) * std::cos(yaw), std::cos(el) * std::sin(yaw), std::sin(el));
    poses.push_back(lookAt(eye, target, rng.uniform(-3, 3) * kDeg));
  }
  return poses;
}

double medianSpacing(const std::vector<Eigen::Vector3f>& pts, std::size_t samples)
{
  if (pts.size() < 2 || samples == 0)
    return 0;
  std::vector<std::uint32_t> order(pts.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return pts[a].x() < pts[b].x() || (pts[a].x() == pts[b].x() && a < b);
  });
  const std::size_t n = std::min(samples, pts.size());
  std::vector<float> d(n);
  for (std::size_t k = 0; k < n; ++k)
    d[k] = nearestOther(pts, order, k * pts.size() / n);
  std::nth_element(d.begin(), d.begin() + n / 2, d.end());
  return d[n / 2];
}

ObjectScanDataset generateObjectScans(const ObjectScanParams& p, std::uint64_t seed, const ProgressCallback& progress)
{
  const std::string problem = validate(p);
  if (!problem.empty())
    throw std::invalid_argument("synth: " + problem);
  const ScopedOmpThreads guard(p.threads);
  ObjectScanDataset d;

  // 1. Objects and their rings of views (sequential draws per object: cheap).
  auto t0 = std::chrono::steady_clock::now();
  d.objects.resize(p.num_objects);
  std::vector<std::vector<Eigen::Matrix4d>> rings(p.num_objects);
  for (int o = 0; o < p.num_objects; ++o) {
    d.objects[o] = makeObject(p, seed, o);
    if (p.clutter_objects > 0)
      d.objects[o].cluttered = makeClutteredScene(d.objects[o], p, seed, o);
    rings[o] = planObjectViews(d.objects[o], p, seed, o);
    report(progress, "objects", static_cast<std::size_t>(o + 1), static_cast<std::size_t>(p.num_objects));
  }
  d.seconds_objects = secondsSince(t0);

  // 2. Views: render (and fuse) in parallel over views; every draw is keyed by (seed, object,
  // view, frame), so the result does not depend on the schedule.
  t0 = std::chrono::steady_clock::now();
  SensorParams base_sensor = p.sensor;
  base_sensor.enable_noise = base_sensor.enable_noise && p.noise;
  base_sensor.enable_dropout = base_sensor.enable_dropout && p.noise;
  base_sensor.sensor_seed = hashKey(p.sensor.sensor_seed, seed, kObjectDomain); // one physical sensor per dataset
  std::vector<std::pair<int, int>> jobs;
  for (int o = 0; o < p.num_objects; ++o)
    for (int v = 0; v < p.views_per_object; ++v)
      jobs.push_back({o, v});
  std::vector<Fragment> raw(jobs.size());
  std::vector<double> spacing(jobs.size(), 0.0);
  std::size_t done = 0;
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t j = 0; j < static_cast<std::int64_t>(jobs.size()); ++j) {
    const int o = jobs[j].first, v = jobs[j].second;
    const Eigen::Matrix4d& pose = rings[o][v];
    Fragment& f = raw[j];
    f.scene = o;
    f.index = v;
    f.pose = pose;
    f.start_kind = "ring";
    const std::uint64_t key =
        hashKey(seed, kObjectDomain, static_cast<std::uint64_t>(o), static_cast<std::uint64_t>(v));
    const SensorParams sensor = objectSensor(base_sensor, d.objects[o].noise_scale);
    if (p.frames_per_view == 1) {
      const DepthFrame frame = renderDepth(d.objects[o].scene, pose, p.camera, sensor, hashKey(key, 0));
      f.frame_poses = {pose};
      f.valid_fraction = frame.validFraction();
      f.points = backProject(frame, p.camera);
    } else {
      // Extra frames from a slightly moved camera, fused by averaging
      // at a voxel finer than the pixel footprint (keeps the single-scan density).
      Rng jitter(hashKey(key, 0x717E5));
      const Vec3 eye = pose.topRightCorner<3, 1>();
      std::vector<DepthFrame> frames(p.frames_per_view);
      std::vector<Eigen::Matrix4d> to_ref(p.frames_per_view);
      f.frame_poses.resize(p.frames_per_view);
      double valid = 0;
      for (int k = 0; k < p.frames_per_view; ++k) {
        Eigen::Matrix4d pk = pose;
        if (k > 0) {
          const Vec3 e2 = eye + Vec3(jitter.normal(), jitter.normal(), jitter.normal()) * p.frame_jitter;
          pk.topRightCorner<3, 1>() = e2; // translation jitter only: the view direction is kept
        }
        f.frame_poses[k] = pk;
        frames[k] = renderDepth(d.objects[o].scene, pk, p.camera, sensor, hashKey(key, static_cast<std::uint64_t>(k)));
        to_ref[k] = pose.inverse() * pk;
        valid += frames[k].validFraction();
      }
      f.valid_fraction = valid / p.frames_per_view;
      FusionParams fusion;
      fusion.method = FusionMethod::VoxelAverage;
      fusion.voxel_size = p.fusion_voxel;
      fusion.max_depth = base_sensor.max_range;
      f.points = fuseFrames(frames, to_ref, p.camera, fusion);
    }
    spacing[j] = medianSpacing(f.points);
    std::size_t now;
#pragma omp atomic capture
    now = ++done;
    report(progress, "views", now, jobs.size());
  }
  // Keep views with enough points, renumbered 0.. per object.
  std::vector<double> kept_spacing;
  std::vector<std::vector<double>> object_spacing(p.num_objects);
  for (std::size_t j = 0; j < raw.size(); ++j) {
    ScannedObject& obj = d.objects[raw[j].scene];
    if (raw[j].points.size() < p.min_points) {
      ++obj.dropped_views;
      continue;
    }
    raw[j].index = obj.views++;
    kept_spacing.push_back(spacing[j]);
    object_spacing[raw[j].scene].push_back(spacing[j]);
    d.views.push_back(std::move(raw[j]));
  }
  for (const ScannedObject& obj : d.objects)
    if (obj.dropped_views > 0) {
      std::ostringstream w;
      w << "object " << obj.scene.index << ": " << obj.dropped_views << " of " << p.views_per_object
        << " views had fewer than " << p.min_points << " points and were dropped";
      d.warnings.push_back(w.str());
    }
  auto median = [](std::vector<double> v) {
    if (v.empty())
      return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  d.spacing_build = median(kept_spacing);
  d.threshold_build = p.overlap_threshold_spacings * d.spacing_build;
  d.seconds_views = secondsSince(t0);

  // 3. Pairs at build scale, where one threshold fits all objects (overlap is scale-free: the
  // threshold scales with the object), with the room datasets' bin-filling selection.
  t0 = std::chrono::steady_clock::now();
  if (d.threshold_build > 0) {
    DatasetParams dp;
    dp.num_pairs = p.num_pairs;
    dp.min_overlap = p.min_overlap;
    dp.max_overlap = p.max_overlap;
    dp.bin_width = p.bin_width;
    dp.overlap_threshold = d.threshold_build;
    Dataset stats;
    d.pairs = makePairs(d.views, dp, seed ^ kObjectDomain, &stats, progress);
    d.bin_edges = stats.bin_edges;
    d.pairs_per_bin = stats.pairs_per_bin;
    d.candidates_per_bin = stats.candidates_per_bin;
    // makePairs words its advice for rooms; for objects the remedy is more objects or views.
    for (std::string w : stats.warnings) {
      const std::string room_advice = "add scenes or fragments per scene";
      const std::size_t at = w.find(room_advice);
      if (at != std::string::npos)
        w.replace(at, room_advice.size(), "add objects, or views (neighbours closer than 360/views deg overlap more)");
      d.warnings.push_back(w);
    }
  } else {
    d.warnings.push_back("no view has enough points: no pairs");
  }

  // 3b. Objects in clutter: each pair's target is rendered again, from farther along the same
  // ray, with the table and the other objects; the pair keeps the object views' overlap.
  if (p.clutter_objects > 0 && !d.pairs.empty()) {
    std::vector<int> targets;
    for (const FragmentPair& pr : d.pairs)
      targets.push_back(pr.target);
    std::sort(targets.begin(), targets.end());
    targets.erase(std::unique(targets.begin(), targets.end()), targets.end());
    std::vector<Fragment> cluttered(targets.size());
#pragma omp parallel for schedule(dynamic, 1)
    for (std::int64_t j = 0; j < static_cast<std::int64_t>(targets.size()); ++j) {
      const Fragment& view = d.views[static_cast<std::size_t>(targets[j])];
      const ScannedObject& obj = d.objects[view.scene];
      const std::uint64_t key =
          hashKey(seed, kClutterDomain, static_cast<std::uint64_t>(view.scene), static_cast<std::uint64_t>(view.index));
      Rng rng(key);
      const double pullback = rng.uniform(p.min_pullback, p.max_pullback);
      // Back along the view's optical axis from what it looks at (the object near the origin),
      // and above the table: a camera below its top would see the slab's underside only.
      const Vec3 eye = view.pose.topRightCorner<3, 1>();
      const Vec3 axis = view.pose.block<3, 1>(0, 2);
      const Vec3 aim = eye + axis * std::max(0.0, eye.dot(-axis));
      // Within the sensor's range: farther, the object would vanish and leave the table.
      const double near = (eye - aim).norm();
      const double far = std::max(near, std::min(near * pullback, 0.8 * base_sensor.max_range));
      Vec3 far_eye = aim + (eye - aim) * (far / std::max(near, 1e-9));
      const double table_top = compoundBounds(obj.scene.primitives).min().z();
      far_eye.z() = std::max(far_eye.z(), table_top + 0.25 * p.build_size);
      const Eigen::Matrix4d pose = lookAt(far_eye, aim, rng.uniform(-3, 3) * kDeg);
      Fragment& f = cluttered[static_cast<std::size_t>(j)];
      f.scene = view.scene;
      f.pose = pose;
      f.start_kind = "cluttered";
      const SensorParams sensor = objectSensor(base_sensor, obj.noise_scale);
      const DepthFrame frame = renderDepth(obj.cluttered, pose, p.camera, sensor, hashKey(key, 0xC1));
      f.frame_poses = {pose};
      f.valid_fraction = frame.validFraction();
      f.points = backProject(frame, p.camera);
    }
    std::vector<int> cluttered_index(d.views.size(), -1);
    for (std::size_t j = 0; j < targets.size(); ++j) {
      ScannedObject& obj = d.objects[cluttered[j].scene];
      cluttered[j].index = obj.views + obj.cluttered_views++;
      cluttered_index[static_cast<std::size_t>(targets[j])] = static_cast<int>(d.views.size());
      d.views.push_back(std::move(cluttered[j]));
    }
    for (FragmentPair& pr : d.pairs)
      pr.target = cluttered_index[static_cast<std::size_t>(pr.target)];

    // Sources as object models: the view and its nearest ring neighbours, in the view's frame,
    // one point per cell of the median spacing (the density of one view).
    if (p.model_views > 1) {
      std::vector<std::vector<int>> ring(d.objects.size());
      for (std::size_t k = 0; k < d.views.size(); ++k)
        if (d.views[k].start_kind == "ring")
          ring[static_cast<std::size_t>(d.views[k].scene)].push_back(static_cast<int>(k));
      std::vector<int> model_index(d.views.size(), -1);
      for (FragmentPair& pr : d.pairs) {
        if (model_index[static_cast<std::size_t>(pr.source)] < 0) {
          const Fragment& view = d.views[static_cast<std::size_t>(pr.source)];
          const std::vector<int>& mine = ring[static_cast<std::size_t>(view.scene)];
          const int n = static_cast<int>(mine.size());
          const int at = static_cast<int>(std::find(mine.begin(), mine.end(), pr.source) - mine.begin());
          Fragment model;
          model.scene = view.scene;
          model.pose = view.pose;
          model.start_kind = "model";
          model.frame_poses = {view.pose};
          model.valid_fraction = view.valid_fraction;
          const Eigen::Matrix4d to_view = view.pose.inverse();
          std::unordered_set<std::uint64_t> cells;
          const double inv = 1.0 / std::max(d.spacing_build, 1e-6);
          // Nearest first: the view, then +1, -1, +2, ... around the ring.
          for (int step = 0; step < std::min(p.model_views, n); ++step) {
            const int offset = (step + 1) / 2 * (step % 2 ? 1 : -1);
            const Fragment& other =
                d.views[static_cast<std::size_t>(mine[static_cast<std::size_t>(((at + offset) % n + n) % n)])];
            const Eigen::Matrix4f into = (to_view * other.pose).cast<float>();
            for (const Eigen::Vector3f& q : other.points) {
              const Eigen::Vector3f x = into.topLeftCorner<3, 3>() * q + into.topRightCorner<3, 1>();
              if (cells.insert(cellOf(x, inv)).second)
                model.points.push_back(x);
            }
          }
          ScannedObject& obj = d.objects[static_cast<std::size_t>(view.scene)];
          model.index = obj.views + obj.cluttered_views + obj.models++;
          model_index[static_cast<std::size_t>(pr.source)] = static_cast<int>(d.views.size());
          d.views.push_back(std::move(model));
        }
        pr.source = model_index[static_cast<std::size_t>(pr.source)];
      }
    }
  }

  // 4. Object scale: points and pose translations times the object's scale; T follows.
  for (Fragment& f : d.views) {
    const double s = d.objects[f.scene].scale;
    const float sf = static_cast<float>(s);
    for (Eigen::Vector3f& q : f.points)
      q *= sf;
    f.pose.topRightCorner<3, 1>() *= s;
    for (Eigen::Matrix4d& fp : f.frame_poses)
      fp.topRightCorner<3, 1>() *= s;
  }
  for (FragmentPair& pr : d.pairs)
    pr.transform = relativeTransform(d.views[pr.source], d.views[pr.target]);
  for (int o = 0; o < p.num_objects; ++o) {
    ScannedObject& obj = d.objects[o];
    obj.spacing = median(object_spacing[o]) * obj.scale;
    obj.overlap_threshold = d.threshold_build * obj.scale;
  }
  d.seconds_pairs = secondsSince(t0);
  return d;
}

} // namespace synth
} // namespace pcl_dgr
