#pragma once
/// @file Hand-held camera motion inside a scene: viewpoint sampling and smooth short clips.

#include <pcl_dgr/synth/random.h>
#include <pcl_dgr/synth/scene.h>

#include <Eigen/Core>

#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

/// @brief Parameters of the camera paths. Angles in degrees, times in seconds.
struct TrajectoryParams {
  double min_height = 1.0; ///< camera height range above the floor
  double max_height = 2.0;
  double clearance = 0.55;     ///< minimum distance to walls and furniture bounding boxes (Kinect: > 0.5 m)
  double min_view_depth = 1.4; ///< accepted viewpoints have a median depth in this range ...
  double max_view_depth = 3.0;
  double min_view_valid = 0.75;   ///< ... and this share of probe rays within the sensor range ...
  double min_view_objects = 0.55; ///< ... and this share of probe rays on furniture or clutter
  double min_pitch_deg = -45;     ///< looking down (negative) to slightly up
  double max_pitch_deg = 5;
  double roll_sigma_deg = 3;
  double clip_duration = 1.7; ///< duration of one fragment (3DMatch: 50 frames at 30 Hz)
  double speed = 0.15;        ///< typical walking speed while scanning (m/s)
  double yaw_rate_deg = 10;   ///< typical panning rate (deg/s)
  double tremor_m = 0.001;    ///< hand tremor per frame (position, m) ...
  double tremor_deg = 0.1;    ///< ... and orientation
};

/// @brief Camera-to-world pose at `eye` looking at `target` (x right, y down, z forward, world z
/// up), rolled by `roll_rad` about the viewing axis.
Eigen::Matrix4d lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double roll_rad = 0.0);

/// @brief How much a viewpoint sees, from a coarse grid of probe rays (Kinect field of view).
struct ViewScore {
  double valid_fraction = 0;  ///< share of rays with a hit within [0.5, 3.5] m
  double median_depth = 0;    ///< median hit distance (misses count as far)
  double object_fraction = 0; ///< share of rays that hit furniture or clutter (not the room shell)
};

/// @brief Scores a viewpoint (camera-to-world pose).
ViewScore probeView(const Scene& scene, const Eigen::Matrix4d& pose);

/// @brief Whether a viewpoint is acceptable: free, within the height range and seeing enough
/// (acceptableEye and acceptableScore of its probeView).
bool acceptableView(const Scene& scene, const Eigen::Matrix4d& pose, const TrajectoryParams& params);

/// @brief The position part of acceptableView: within the height range and `clearance` from
/// walls and furniture bounding boxes.
bool acceptableEye(const Scene& scene, const Eigen::Vector3d& eye, const TrajectoryParams& params);

/// @brief The view part of acceptableView: enough valid and object rays, median depth in range.
bool acceptableScore(const ViewScore& score, const TrajectoryParams& params);

/// @brief The looser checks for views that continue a camera path (planClips' continued clips,
/// frames of a sequence where the smooth path itself fails the normal checks): clearance 0.3 m,
/// 40 % valid and 10 % object rays, median depth 0.7-3.4 m (each only where looser than `params`).
TrajectoryParams relaxedViewChecks(const TrajectoryParams& params);

/// @brief A random free viewpoint that sees enough of the scene at a moderate distance.
/// @return false when none was found in `max_tries` attempts (pose is then left unchanged).
bool sampleViewpoint(const Scene& scene, const TrajectoryParams& params, Rng& rng, Eigen::Matrix4d& pose,
                     int max_tries = 600);

/// @brief A viewpoint near `base`: shifted by up to `magnitude * max_shift` metres and turned by
/// up to `magnitude * max_turn_deg`. Used to revisit a place so that fragment pairs cover the
/// whole overlap range. @return false when no acceptable perturbation was found.
bool perturbViewpoint(const Scene& scene, const Eigen::Matrix4d& base, double magnitude, double max_shift,
                      double max_turn_deg, const TrajectoryParams& params, Rng& rng, Eigen::Matrix4d& pose,
                      int max_tries = 80);

/// @brief A smooth hand-held clip of `frames` camera poses starting at `start` (which is the
/// first pose, exactly): velocity and panning follow Ornstein-Uhlenbeck processes, the camera
/// turns back before it gets closer than the clearance to anything, plus per-frame tremor.
std::vector<Eigen::Matrix4d> makeClip(const Scene& scene, const Eigen::Matrix4d& start, int frames,
                                      const TrajectoryParams& params, Rng& rng);

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
