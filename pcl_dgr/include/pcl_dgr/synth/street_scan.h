#pragma once
/// @file Synthetic STREETS scanned by a spinning LiDAR on a car: city blocks (building facades
/// with recessed windows, balconies and cornices, yards with hedges and fences, parked cars,
/// poles, trees with scattered foliage returns, sidewalks with kerbs, sloped ground), driven
/// around twice, the second lap in the opposite direction in the other lane, with moving cars
/// on the road. Scan pairs 10-30 m apart (the KITTI protocol's rule), sequential and revisits,
/// with exact ground truth.
///
/// @code
///   pcl_dgr::synth::StreetScanParams params;
///   params.num_streets = 4;
///   params.num_pairs = 100;
///   const pcl_dgr::synth::StreetScanDataset data = pcl_dgr::synth::generateStreetScans(params, 7);
///   for (const auto& pair : data.pairs) {
///     const auto& src = data.scans[pair.source].points; // source sensor frame (x forward, z up)
///     const auto& tgt = data.scans[pair.target].points;
///     // p_tgt = pair.transform * p_src (mid-sweep poses)
///   }
/// @endcode

#include <pcl_dgr/synth/dataset.h>
#include <pcl_dgr/synth/lidar.h>
#include <pcl_dgr/synth/scene.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

/// @brief Version of the street generator; bump when the output for a given seed changes.
inline constexpr const char* kStreetScanVersion = "1.0.1";

/// @brief Everything that defines a street dataset (together with the seed).
struct StreetScanParams {
  int num_streets = 4;   ///< city blocks, each driven around twice
  double min_block = 60; ///< side lengths of the block's road loop (m), drawn per block
  double max_block = 140;
  double scan_spacing = 2.0; ///< metres driven between candidate scans
  double min_speed = 4;      ///< m/s, drawn per lap (the sweep's motion distortion grows with it)
  double max_speed = 12;
  double sensor_height = 1.73; ///< above the road (KITTI's Velodyne)
  int moving_cars = 5;         ///< cars driving on the block's road
  int num_pairs = 100;
  double min_distance = 10; ///< metres between the two sensor positions of a pair
  double max_distance = 30;
  double bin_width = 5;           ///< pairs are spread evenly over distance bins of this width
  double revisit_share = 0.3;     ///< share of pairs whose scans come from different laps
  double overlap_threshold = 0.3; ///< distance for the reported overlap ratio (m)
  LidarModel lidar = LidarModel::hdl64();
  LidarParams lidar_params;
  bool noise = true; ///< range noise, calibration errors and dropouts (false: exact ranges)
  int threads = 0;   ///< OpenMP threads; 0 = the OpenMP default
};

/// @brief Checks parameters; returns an empty string when they are valid, else the problems.
std::string validate(const StreetScanParams& params);

/// @brief One car on the road: where it starts on the loop and how fast it drives.
struct MovingCar {
  int lane = 0;     ///< 0: the first lap's lane, 1: the other
  double start = 0; ///< arc length along the loop at time 0 (m)
  double speed = 0; ///< m/s, signed: > 0 along the loop's direction
  Eigen::Vector3d size = Eigen::Vector3d(4.5, 1.8, 1.5);
};

/// @brief One block: its static geometry and the loop road around it.
struct Street {
  Scene scene;                  ///< static geometry (world frame, z up)
  double length = 0, width = 0; ///< road loop's centreline rectangle [0, length] x [0, width]
  double corner_radius = 0;
  double lane_offset = 0;          ///< distance of a lane's centre from the centreline
  double slope_x = 0, slope_y = 0; ///< ground z = slope_x x + slope_y y
  int buildings = 0, parked_cars = 0, trees = 0, poles = 0;
  std::vector<MovingCar> moving;
};

/// @brief Builds block `index` of a seed. Deterministic per (seed, index).
Street makeStreet(const StreetScanParams& params, std::uint64_t seed, int index);

/// @brief Point on the road loop at arc length s (wraps), lane 0 or 1, and its heading (rad).
Eigen::Vector3d loopPoint(const Street& street, double s, int lane, double* heading = nullptr);

/// @brief Length of the loop road (centreline).
double loopLength(const Street& street);

/// @brief One candidate scan of a drive: where and when it starts.
struct DriveScan {
  int lap = 0;                                        ///< 0: first lap, 1: second lap in the opposite direction
  double arc = 0;                                     ///< arc length at mid-sweep along the lap's own direction
  double speed = 0;                                   ///< m/s during this lap
  double time = 0;                                    ///< seconds since the drive began, at the start of the sweep
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity(); ///< sensor -> world at mid-sweep
};

/// @brief The drive of a block: candidate scans every scan_spacing metres over both laps.
std::vector<DriveScan> planDrive(const Street& street, const StreetScanParams& params, std::uint64_t seed, int index);

/// @brief Sensor -> world pose of the drive at `time` (s since the drive began), in the lap of `scan`.
Eigen::Matrix4d drivePose(const Street& street, const StreetScanParams& params, const DriveScan& scan, double time);

/// @brief A generated street dataset. Scans are Fragment records (scene = block, index = scan
/// number in its drive, pose = sensor -> world at mid-sweep, points in the sensor frame), so the
/// writers of the room datasets apply; only scans that some pair uses are rendered.
struct StreetScanDataset {
  std::vector<Street> streets;
  std::vector<Fragment> scans;
  std::vector<FragmentPair> pairs; ///< overlap at params.overlap_threshold
  std::vector<double> distances;   ///< per pair: metres between the sensor positions
  std::vector<int> revisit;        ///< per pair: 1 when the scans come from different laps
  std::vector<double> bin_edges;   ///< distance bins
  std::vector<int> pairs_per_bin;
  std::vector<int> candidates_per_bin;
  double seconds_streets = 0, seconds_scans = 0, seconds_pairs = 0;
  std::vector<std::string> warnings;
};

/// @brief The whole pipeline: blocks, drives, pairs, scans. Deterministic per (params, seed),
/// whatever the thread count.
StreetScanDataset generateStreetScans(const StreetScanParams& params, std::uint64_t seed,
                                      const ProgressCallback& progress = {});

/// @brief A drive as a scan sequence, for multi-way registration and loop closure: the
/// keyframes of both laps around one block, in drive order, with exact poses and a drifting
/// odometry between consecutive keyframes (what a LiDAR or wheel odometry hands a mapping back end).
struct StreetDriveParams {
  /// Block, sensor, speeds and moving cars; scan_spacing is the distance between keyframes. The
  /// pair-selection fields (num_streets, num_pairs, min/max_distance, bin_width, revisit_share)
  /// are not used.
  StreetScanParams base;
  double pair_max_distance = 15; ///< StreetDrive::pairs holds every pair of keyframes this close (m)
  /// Odometry error of one step, drawn independently per step (a random walk, so the drift grows
  /// with the distance driven): translation, per axis, as a share of the step's length ...
  double odometry_translation_noise = 0.02;
  /// ... and heading in degrees per metre driven (roll and pitch a fifth of it).
  double odometry_rotation_noise_deg = 0.05;
};

/// @brief Checks parameters; returns an empty string when they are valid, else the problems.
std::string validate(const StreetDriveParams& params);

/// @brief The keyframes of one block's drive (see StreetDriveParams).
struct StreetDrive {
  Street street;
  /// In drive order: scans[k].index == k, pose = sensor -> world at mid-sweep, points in the
  /// sensor frame; start_kind is "lap0" or "lap1".
  std::vector<Fragment> scans;
  /// Every pair i < j within pair_max_distance: target = i, source = j, transform = T_ij with
  /// p_i = T_ij p_j (the gt.log convention), overlap at base.overlap_threshold.
  std::vector<FragmentPair> pairs;
  std::vector<int> revisit; ///< per pair: 1 when its keyframes come from different laps (loop closures)
  /// odometry[k] maps keyframe k + 1 into keyframe k (p_k = odometry[k] p_{k+1}): the true motion
  /// with the step's error on top.
  std::vector<Eigen::Matrix4d> odometry;
  double length = 0; ///< metres driven from the first keyframe to the last
  double seconds_scans = 0, seconds_pairs = 0;
};

/// @brief Drives around block `block` of the seed (the block generateStreetScans makes for that
/// index) and renders every keyframe. Deterministic per (params, seed, block), whatever the
/// thread count. Progress stages: "scans", "pairs".
StreetDrive generateStreetDrive(const StreetDriveParams& params, std::uint64_t seed, int block,
                                const ProgressCallback& progress = {});

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
