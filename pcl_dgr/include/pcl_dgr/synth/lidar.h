#pragma once
/// @file Virtual spinning multi-beam LiDAR (Velodyne-like): a column of beams at fixed
/// elevations sweeps 360 degrees, each beam fired once per azimuth step; range limits, range
/// noise, per-beam calibration error, dropouts and the motion of the sensor during the sweep.
///
/// Sensor frame: x forward, y left, z up (the Velodyne and KITTI convention). The sweep starts
/// and ends behind the sensor (azimuth 180 deg) and turns clockwise seen from above, as a
/// Velodyne does. Points are reported in the sensor frame AT THEIR FIRING TIME, unmodified, as a
/// driver that does not de-skew reports them; ground truth refers to the mid-sweep pose, so a
/// moving sensor's scan is distorted by up to +-speed * period / 2 as real scans are.

#include <pcl_dgr/synth/scene.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

/// @brief Beam pattern and ranging of one LiDAR model.
struct LidarModel {
  std::string name = "hdl64";
  std::vector<double> elevations_deg; ///< one per beam
  int columns = 2083;                 ///< azimuth steps per revolution
  double period = 0.1;                ///< seconds per revolution (10 Hz)
  double min_range = 0.9;
  double max_range = 120;
  double range_sigma = 0.02;          ///< white range noise (m)
  double beam_bias_sigma = 0.01;      ///< per-beam range offset, fixed per sensor (m)
  double beam_angle_sigma_deg = 0.03; ///< per-beam elevation calibration error, fixed per sensor

  /// @brief Velodyne HDL-64E (KITTI): 64 beams, +2.0 to -24.33 deg, 0.17 deg azimuth steps, 120 m.
  static LidarModel hdl64();
  /// @brief Velodyne HDL-32E: 32 beams, +10.67 to -30.67 deg, 0.17 deg steps, 100 m.
  static LidarModel hdl32();
  /// @brief A 128-beam sensor (VLS-128 / OS1-128 class): +15 to -25 deg, 0.2 deg steps, 200 m.
  static LidarModel beams128();
  /// @brief The model of a name ("hdl64", "hdl32", "128"); throws std::invalid_argument otherwise.
  static LidarModel byName(const std::string& name);
};

/// @brief Missing returns and the mounting of the sensor.
struct LidarParams {
  bool noise = true;                      ///< range noise and beam calibration errors
  bool dropout = true;                    ///< the missing-return effects below (range limits always apply)
  double random_dropout = 0.01;           ///< isolated lost returns
  double far_dropout = 0.35;              ///< extra loss probability at max_range, growing with (range / max)^2
  double grazing_dropout_cos = 0.12;      ///< returns at |cos(incidence)| below this fade out linearly
  double dark_dropout = 0.5;              ///< loss on Material::Dark surfaces (Absorbing never returns)
  double foliage_pass = 0.45;             ///< chance that a beam passes a foliage primitive and goes on
  double foliage_sigma = 0.06;            ///< extra range scatter of foliage returns (m)
  std::uint64_t sensor_seed = 0x11DA5ull; ///< seed of the per-beam calibration errors
};

/// @brief Pose of the sensor (sensor -> world) at a time in [0, period] of the sweep.
using SensorPoseAt = std::function<Eigen::Matrix4d(double t)>;

/// @brief One sweep.
struct LidarScan {
  std::vector<Eigen::Vector3f> points; ///< sensor frame at each point's firing time
  std::vector<std::uint16_t> beam;     ///< beam index of each point
  std::vector<float> time;             ///< firing time within the sweep (s)
  std::size_t rays = 0;                ///< beams fired (beams x columns)
};

/// @brief Casts one sweep through `scene`. Deterministic per (frame_key, ray) whatever the number
/// of OpenMP threads.
LidarScan scanLidar(const Scene& scene, const SensorPoseAt& pose_at, const LidarModel& model, const LidarParams& params,
                    std::uint64_t frame_key);

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
