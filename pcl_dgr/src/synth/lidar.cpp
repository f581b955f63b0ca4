// Virtual spinning LiDAR (see lidar.h and docs/synthetic_data.md, "Streets").
#include <pcl_dgr/synth/lidar.h>
#include <pcl_dgr/synth/parallel.h>
#include <pcl_dgr/synth/random.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pcl_dgr {
namespace synth {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

std::vector<double> linear(double first, double last, int n)
{
  std::vector<double> e(n);
  for (int i = 0; i < n; ++i)
    e[i] = first + (last - first) * i / (n - 1);
  return e;
}
} // namespace

LidarModel LidarModel::hdl64()
{
  LidarModel m;
  m.name = "hdl64";
  // Two blocks of 32 lasers: 1/3 deg apart above -8.33 deg, 1/2 deg apart below.
  m.elevations_deg = linear(2.0, -8.333, 32);
  const std::vector<double> lower = linear(-8.833, -24.333, 32);
  m.elevations_deg.insert(m.elevations_deg.end(), lower.begin(), lower.end());
  m.columns = 2083;
  m.min_range = 0.9;
  m.max_range = 120;
  m.range_sigma = 0.02;
  return m;
}

LidarModel LidarModel::hdl32()
{
  LidarModel m;
  m.name = "hdl32";
  m.elevations_deg = linear(10.667, -30.667, 32);
  m.columns = 2170;
  m.min_range = 1.0;
  m.max_range = 100;
  m.range_sigma = 0.02;
  return m;
}

LidarModel LidarModel::beams128()
{
  LidarModel m;
  m.name = "128";
  // Denser around the horizon, as the 128-beam sensors are: 0.2 deg within +-5 deg, wider outside.
  std::vector<double> e;
  for (double a = 15.0; a > 5.0 + 1e-9; a -= 0.5)
    e.push_back(a); // 20 beams
  for (int i = 0; i < 72; ++i)
    e.push_back(5.0 - 10.0 * i / 71.0); // 72 beams
  for (int i = 1; i <= 36; ++i)
    e.push_back(-5.0 - 20.0 * i / 36.0); // 36 beams down to -25
  m.elevations_deg = e;
  m.columns = 1800;
  m.min_range = 1.0;
  m.max_range = 200;
  m.range_sigma = 0.03;
  return m;
}

LidarModel LidarModel::byName(const std::string& name)
{
  if (name == "hdl64")
    return hdl64();
  if (name == "hdl32")
    return hdl32();
  if (name == "128" || name == "beams128")
    return beams128();
  throw std::invalid_argument("unknown LiDAR model '" + name + "' (expected hdl64, hdl32 or 128)");
}

LidarScan scanLidar(const Scene& scene, const SensorPoseAt& pose_at, const LidarModel& model, const LidarParams& params,
                    std::uint64_t frame_key)
{
  if (model.elevations_deg.empty() || model.columns < 1 || !(model.max_range > model.min_range))
    throw std::invalid_argument("scanLidar: a LiDAR model needs beams, columns and min_range < max_range");
  const int beams = static_cast<int>(model.elevations_deg.size());
  // Calibration errors of this physical sensor: fixed per sensor seed, not per sweep.
  std::vector<double> true_elevation(beams), bias(beams, 0.0);
  for (int b = 0; b < beams; ++b) {
    const std::uint64_t key = hashKey(params.sensor_seed, 0xCA11B, static_cast<std::uint64_t>(b));
    true_elevation[b] = model.elevations_deg[b] * kDeg;
    if (params.noise) {
      true_elevation[b] += model.beam_angle_sigma_deg * kDeg * counterNormal(key, 0);
      bias[b] = model.beam_bias_sigma * counterNormal(key, 1);
    }
  }
  std::vector<double> cos_e(beams), sin_e(beams), cos_true(beams), sin_true(beams);
  for (int b = 0; b < beams; ++b) {
    cos_e[b] = std::cos(model.elevations_deg[b] * kDeg);
    sin_e[b] = std::sin(model.elevations_deg[b] * kDeg);
    cos_true[b] = std::cos(true_elevation[b]);
    sin_true[b] = std::sin(true_elevation[b]);
  }
  std::vector<Eigen::Matrix4d> poses(model.columns);
  for (int c = 0; c < model.columns; ++c)
    poses[c] = pose_at(model.period * (c + 0.5) / model.columns);

  struct Column {
    std::vector<Eigen::Vector3f> points;
    std::vector<std::uint16_t> beam;
  };
  std::vector<Column> columns(model.columns);
#pragma omp parallel for schedule(dynamic, 16) if (!detail::inParallel())
  for (int c = 0; c < model.columns; ++c) {
    const double azimuth = kPi - 2.0 * kPi * (c + 0.5) / model.columns; // clockwise from behind
    const double ca = std::cos(azimuth), sa = std::sin(azimuth);
    const Eigen::Matrix3d R = poses[c].topLeftCorner<3, 3>();
    const Eigen::Vector3f o = poses[c].topRightCorner<3, 1>().cast<float>();
    Column& out = columns[c];
    for (int b = 0; b < beams; ++b) {
      const std::uint64_t ray = static_cast<std::uint64_t>(c) * static_cast<std::uint64_t>(beams) + b;
      const Eigen::Vector3d fired(cos_true[b] * ca, cos_true[b] * sa, sin_true[b]);
      const Eigen::Vector3f d = (R * fired).cast<float>();
      float t_min = static_cast<float>(model.min_range);
      RayHit hit;
      bool returned = false;
      double scatter = 0;
      for (int bounce = 0; bounce < 4; ++bounce) {
        if (!scene.intersect(o, d, t_min, static_cast<float>(model.max_range), hit))
          break;
        const Material m = scene.primitives[hit.primitive].material;
        if (m == Material::Absorbing)
          break;
        if (m == Material::Foliage) {
          if (params.dropout && counterUniform(frame_key, 16 * ray + 8 + bounce) < params.foliage_pass) {
            t_min = hit.t + 0.05f;
            continue;
          }
          if (params.noise)
            scatter = params.foliage_sigma * counterNormal(frame_key, 16 * ray + 12 + bounce);
        }
        if (params.dropout) {
          const double r = hit.t / model.max_range;
          double loss = params.random_dropout + params.far_dropout * r * r;
          const double cosi = std::abs(hit.normal.dot(d));
          if (cosi < params.grazing_dropout_cos)
            loss += 1.0 - cosi / params.grazing_dropout_cos;
          if (m == Material::Dark)
            loss += params.dark_dropout;
          if (counterUniform(frame_key, 16 * ray) < loss)
            break;
        }
        returned = true;
        break;
      }
      if (!returned)
        continue;
      double range = hit.t + scatter;
      if (params.noise)
        range += bias[b] + model.range_sigma * counterNormal(frame_key, 16 * ray + 1);
      if (range < model.min_range || range > model.max_range)
        continue;
      // The driver reports the nominal beam angle, not the true one.
      out.points.emplace_back(static_cast<float>(range * cos_e[b] * ca), static_cast<float>(range * cos_e[b] * sa),
                              static_cast<float>(range * sin_e[b]));
      out.beam.push_back(static_cast<std::uint16_t>(b));
    }
  }
  LidarScan scan;
  scan.rays = static_cast<std::size_t>(beams) * static_cast<std::size_t>(model.columns);
  std::size_t total = 0;
  for (const Column& col : columns)
    total += col.points.size();
  scan.points.reserve(total);
  scan.beam.reserve(total);
  scan.time.reserve(total);
  for (int c = 0; c < model.columns; ++c) {
    const float t = static_cast<float>(model.period * (c + 0.5) / model.columns);
    scan.points.insert(scan.points.end(), columns[c].points.begin(), columns[c].points.end());
    scan.beam.insert(scan.beam.end(), columns[c].beam.begin(), columns[c].beam.end());
    scan.time.insert(scan.time.end(), columns[c].points.size(), t);
  }
  return scan;
}

} // namespace synth
} // namespace pcl_dgr
