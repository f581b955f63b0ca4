// Virtual structured-light depth camera.
//
// Pass 1 casts one (laterally jittered) ray per pixel. Pass 2 turns exact depths into
// measurements: missing data (range, projector shadow, grazing angle, discontinuities, IR-dark
// materials, blobs, border) and noise in disparity space (correlated + white noise, a static
// per-sensor bias, 1/8-pixel quantisation). Both passes read only immutable inputs and write only
// their own pixel, and every random number is a counter-based draw keyed by (frame, pixel), so
// the image does not depend on the thread count.
#include <pcl_dgr/synth/parallel.h>

#include <pcl_dgr/synth/random.h>
#include <pcl_dgr/synth/sensor.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace pcl_dgr {
namespace synth {

namespace {

constexpr double kHalfPi = 1.5707963267948966;

/// Smooth random field: Gaussian values on a square lattice, interpolated with smoothstep weights
/// and renormalised so that the field has unit variance everywhere.
class Lattice {
public:
  Lattice(std::uint64_t key, double width, double height, double spacing)
      : spacing_(std::max(1e-6, spacing)), gw_(static_cast<int>(std::ceil(width / spacing_)) + 2),
        gh_(static_cast<int>(std::ceil(height / spacing_)) + 2), v_(static_cast<std::size_t>(gw_) * gh_)
  {
    for (std::size_t i = 0; i < v_.size(); ++i)
      v_[i] = static_cast<float>(counterNormal(key, i));
  }
  double operator()(double x, double y) const
  {
    const double gx = std::max(0.0, x / spacing_), gy = std::max(0.0, y / spacing_);
    const int ix = std::min(gw_ - 2, static_cast<int>(gx)), iy = std::min(gh_ - 2, static_cast<int>(gy));
    const double fx = std::min(1.0, gx - ix), fy = std::min(1.0, gy - iy);
    const double wx = fx * fx * (3 - 2 * fx), wy = fy * fy * (3 - 2 * fy);
    const float* r0 = &v_[static_cast<std::size_t>(iy) * gw_ + ix];
    const float* r1 = r0 + gw_;
    const double val = (1 - wy) * ((1 - wx) * r0[0] + wx * r0[1]) + wy * ((1 - wx) * r1[0] + wx * r1[1]);
    const double norm = std::sqrt(((1 - wx) * (1 - wx) + wx * wx) * ((1 - wy) * (1 - wy) + wy * wy));
    return val / norm;
  }

private:
  double spacing_;
  int gw_, gh_;
  std::vector<float> v_;
};

/// Smooth 3D random field of unit variance (trilinear value noise with smoothstep weights), used
/// for IR-dark surfaces: the same patches stay missing in every frame.
double valueNoise3(std::uint64_t key, const Eigen::Vector3f& p, double cell)
{
  const double gx = p.x() / cell, gy = p.y() / cell, gz = p.z() / cell;
  const double fx = std::floor(gx), fy = std::floor(gy), fz = std::floor(gz);
  const std::int64_t ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy),
                     iz = static_cast<std::int64_t>(fz);
  double w[3] = {gx - fx, gy - fy, gz - fz};
  for (double& x : w)
    x = x * x * (3 - 2 * x);
  double val = 0, norm = 0;
  for (int c = 0; c < 8; ++c) {
    const double wc = ((c & 1) ? w[0] : 1 - w[0]) * ((c & 2) ? w[1] : 1 - w[1]) * ((c & 4) ? w[2] : 1 - w[2]);
    val += wc * counterNormal(hashKey(key, static_cast<std::uint64_t>(ix + (c & 1)),
                                      static_cast<std::uint64_t>(iy + ((c >> 1) & 1)),
                                      static_cast<std::uint64_t>(iz + ((c >> 2) & 1))),
                              0);
    norm += wc * wc;
  }
  return val / std::sqrt(norm);
}

inline double smoothstep01(double x)
{
  x = std::min(1.0, std::max(0.0, x));
  return x * x * (3 - 2 * x);
}

// Sub-stream counters of one pixel's key.
enum : std::uint64_t {
  kNormJitterU = 0,
  kNormJitterV = 1,
  kNormWhite = 2,
  kNormCoherence = 3,
  kUniGrazing = 20,
  kUniRandom = 21,
  kUniEdge = 22,
  kUniFly = 23,
  kUniFlyMix = 24,
  kUniDark = 25
};

} // namespace

CameraIntrinsics CameraIntrinsics::kinect(int width, int height)
{
  CameraIntrinsics c;
  c.width = width;
  c.height = height;
  const double sx = 640.0 / width, sy = 480.0 / height;
  c.fx = 585.0 / sx;
  c.fy = 585.0 / sy;
  c.cx = (320.0 - (sx - 1) / 2) / sx;
  c.cy = (240.0 - (sy - 1) / 2) / sy;
  return c;
}

double DepthFrame::validFraction() const
{
  if (depth.empty())
    return 0.0;
  std::size_t n = 0;
  for (float d : depth)
    n += d > 0;
  return static_cast<double>(n) / depth.size();
}

double axialSigma(const SensorParams& p, double z, double incidence_rad)
{
  const double th = std::min(std::abs(incidence_rad), kHalfPi - 0.05);
  const double angular = p.sigma_angle / std::sqrt(std::max(z, 1e-3)) * th * th / ((kHalfPi - th) * (kHalfPi - th));
  return p.sigma_a + p.sigma_b * (z - p.sigma_z0) * (z - p.sigma_z0) + angular;
}

double quantisationStep(const SensorParams& p, double z)
{
  if (p.disparity_subpixel <= 0)
    return 0.0;
  return z * z / (p.baseline * p.disparity_focal_px * p.disparity_subpixel);
}

DepthFrame renderDepth(const Scene& scene, const Eigen::Matrix4d& pose, const CameraIntrinsics& cam,
                       const SensorParams& p, std::uint64_t frame_key)
{
  const int W = cam.width, H = cam.height;
  const std::size_t N = static_cast<std::size_t>(W) * H;
  DepthFrame f;
  f.width = W;
  f.height = H;
  f.depth.assign(N, 0.0f);
  f.true_depth.assign(N, 0.0f);
  f.cos_incidence.assign(N, 0.0f);
  f.primitive.assign(N, -1);
  std::vector<float> hit_t(N, 0.0f);         // raw hit distance (any range), 0 = no hit
  std::vector<Eigen::Vector3f> hit_point(N); // world position of the hit

  const Eigen::Matrix3f R = pose.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f origin = pose.topRightCorner<3, 1>().cast<float>();
  const double s = cam.scale();
  const double lateral = p.enable_noise ? p.lateral_sigma_px * s : 0.0;
  const std::uint64_t pixel_base = hashKey(frame_key, 0x9E7);

  // Pass 1: ray casting.
#pragma omp parallel for schedule(dynamic, 4) if (!detail::inParallel())
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const std::uint64_t pk = splitMix64(pixel_base + i);
      double du = 0, dv = 0;
      if (lateral > 0) {
        du = lateral * counterNormal(pk, kNormJitterU);
        dv = lateral * counterNormal(pk, kNormJitterV);
      }
      const Eigen::Vector3f dc(static_cast<float>((u + du - cam.cx) / cam.fx),
                               static_cast<float>((v + dv - cam.cy) / cam.fy), 1.0f);
      const Eigen::Vector3f dw = R * dc;
      RayHit hit;
      if (scene.intersect(origin, dw, 1e-3f, 50.0f, hit)) {
        hit_t[i] = hit.t;
        hit_point[i] = origin + dw * hit.t;
        f.primitive[i] = hit.primitive;
        f.cos_incidence[i] = std::abs(hit.normal.dot(dw)) / dw.norm();
        if (hit.t >= p.min_range && hit.t <= p.max_range)
          f.true_depth[i] = hit.t;
      }
    }
  }

  // Pass 1.5: pixels at a depth discontinuity (a 4-neighbour differs by more than edge_jump_rel,
  // or sees nothing at all).
  std::vector<std::uint8_t> edge(N, 0);
  std::vector<float> edge_other(N, 0.0f); // the other side's depth, for flying pixels
#pragma omp parallel for schedule(static) if (!detail::inParallel())
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const float t = hit_t[i];
      if (t <= 0)
        continue;
      const int nu[4] = {u - 1, u + 1, u, u};
      const int nv[4] = {v, v, v - 1, v + 1};
      float other = 0;
      for (int k = 0; k < 4; ++k) {
        if (nu[k] < 0 || nu[k] >= W || nv[k] < 0 || nv[k] >= H)
          continue;
        const float tn = hit_t[static_cast<std::size_t>(nv[k]) * W + nu[k]];
        if (tn <= 0) {
          edge[i] = 1;
          continue;
        }
        if (std::abs(tn - t) > p.edge_jump_rel * std::min(tn, t)) {
          edge[i] = 1;
          if (other == 0 || std::abs(tn - t) > std::abs(other - t))
            other = tn;
        }
      }
      edge_other[i] = other;
    }

  // Fields shared by all pixels of this frame (and, for the static bias, of the whole sensor).
  const Lattice correlated(hashKey(frame_key, 0xC022), W, H, p.correlation_length_px * s);
  const Lattice fine(hashKey(frame_key, 0xF1E), W, H, p.fine_length_px * s);
  // Failure of the stereo matching is spatially coherent (it happens per correlation window):
  // dropout decisions compare a probability with a smooth-plus-white uniform field q(u, v).
  const Lattice coherence(hashKey(frame_key, 0xC0E5), W, H, 4.0 * s);
  const Lattice holes_coarse(hashKey(frame_key, 0x4013), W, H, p.hole_size_px * s);
  const Lattice holes_fine(hashKey(frame_key, 0x4014), W, H, 0.35 * p.hole_size_px * s);
  const Lattice bias(hashKey(p.sensor_seed, 0xB1A5), 640, 480, 96.0);
  // Gaussian quantile for the blob threshold.
  const double hole_threshold = (p.hole_fraction > 0 && p.hole_fraction < 1) ? normalQuantile(1.0 - p.hole_fraction)
                                                                             : std::numeric_limits<double>::infinity();
  const double dark_threshold = normalQuantile(std::min(0.999, std::max(0.001, p.dark_dropout)));
  const double bf = p.baseline * p.disparity_focal_px;
  const Eigen::Vector3f projector = origin + R * Eigen::Vector3f(static_cast<float>(p.baseline), 0, 0);
  const int right_border = static_cast<int>(std::lround(p.right_border_px * s));
  const double cos_start = std::cos(p.grazing_start_deg * M_PI / 180.0);
  const double graze_span = (p.grazing_end_deg - p.grazing_start_deg) * M_PI / 180.0;
  const int edge_radius = std::max(0, static_cast<int>(std::lround(p.edge_width_px * s)));

  // Pass 2: measurement model.
#pragma omp parallel for schedule(dynamic, 4) if (!detail::inParallel())
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      double z = f.true_depth[i];
      if (z <= 0)
        continue;
      const std::uint64_t pk = splitMix64(pixel_base + i);
      const double cosi = f.cos_incidence[i];
      if (p.enable_dropout) {
        if (u >= W - right_border)
          continue;
        const Material m = scene.primitives[f.primitive[i]].material;
        if (m == Material::Absorbing)
          continue;
        const double q =
            0.5 * std::erfc(-(0.8 * coherence(u, v) + 0.6 * counterNormal(pk, kNormCoherence)) * M_SQRT1_2);
        if (cosi < cos_start) {
          const double theta = std::acos(std::min(1.0, std::max(0.0, cosi)));
          const double pd = smoothstep01((theta - p.grazing_start_deg * M_PI / 180.0) / std::max(1e-6, graze_span));
          if (q < pd)
            continue;
        }
        if (counterUniform(pk, kUniRandom) < p.random_dropout)
          continue;
        if (0.8 * holes_coarse(u, v) + 0.6 * holes_fine(u, v) > hole_threshold)
          continue;
        // Discontinuities: losses fade out over edge_width pixels from the edge.
        int dist = edge_radius + 1;
        for (int dv = -edge_radius; dv <= edge_radius && dist > 0; ++dv)
          for (int du = -edge_radius; du <= edge_radius; ++du) {
            const int uu = u + du, vv = v + dv;
            if (uu < 0 || vv < 0 || uu >= W || vv >= H)
              continue;
            if (edge[static_cast<std::size_t>(vv) * W + uu])
              dist = std::min(dist, std::max(std::abs(du), std::abs(dv)));
          }
        if (dist <= edge_radius && q < p.edge_dropout * (1.0 - static_cast<double>(dist) / (edge_radius + 1)))
          continue;
        if (dist == 0 && edge_other[i] > 0 && counterUniform(pk, kUniFly) < p.flying_pixel)
          z = z + 0.5 * counterUniform(pk, kUniFlyMix) * (edge_other[i] - z);
        const Eigen::Vector3f& X = hit_point[i];
        if (m == Material::Dark) {
          // Blobs fixed on the surface (about 5 cm across) plus frame-to-frame flicker.
          const double n3 = valueNoise3(p.sensor_seed, X, 0.05);
          if (n3 < dark_threshold || q < 0.15)
            continue;
        }
        if (p.projector_shadow) {
          const Eigen::Vector3f sd = X - projector;
          const float len = sd.norm();
          if (len > 1e-3f && scene.occluded(projector, sd, 1e-4f, 1.0f - 0.01f / len))
            continue;
        }
      }
      if (p.enable_noise) {
        const double sigma = axialSigma(p, z, std::acos(std::min(1.0, std::max(0.0, cosi))));
        const double qs = quantisationStep(p, z);
        const double sn = std::sqrt(std::max(sigma * sigma - qs * qs / 12.0, 0.0625 * sigma * sigma));
        const double fc = std::min(1.0, std::max(0.0, p.correlated_fraction));
        const double ff = std::min(1.0 - fc, std::max(0.0, p.fine_fraction));
        const double n = sn * (std::sqrt(1 - fc - ff) * counterNormal(pk, kNormWhite) +
                               std::sqrt(fc) * correlated(u, v) + std::sqrt(ff) * fine(u, v));
        const double uf = u / s + (1 / s - 1) / 2, vf = v / s + (1 / s - 1) / 2; // full-size pixel coordinates
        double disp = bf / z + n * bf / (z * z) + p.static_distortion_px * bias(uf, vf);
        if (p.disparity_subpixel > 0)
          disp = std::round(disp * p.disparity_subpixel) / p.disparity_subpixel;
        if (disp <= 0)
          continue;
        z = bf / disp;
      }
      if (z < p.min_range || z > p.max_range)
        continue;
      f.depth[i] = static_cast<float>(z);
    }
  }
  return f;
}

std::vector<Eigen::Vector3f> backProject(const DepthFrame& frame, const CameraIntrinsics& cam)
{
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(frame.depth.size());
  for (int v = 0; v < frame.height; ++v)
    for (int u = 0; u < frame.width; ++u) {
      const float z = frame.depth[static_cast<std::size_t>(v) * frame.width + u];
      if (z <= 0)
        continue;
      pts.emplace_back(static_cast<float>((u - cam.cx) * z / cam.fx), static_cast<float>((v - cam.cy) * z / cam.fy), z);
    }
  return pts;
}

} // namespace synth
} // namespace pcl_dgr
