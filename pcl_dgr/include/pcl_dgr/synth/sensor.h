#pragma once
/// @file Virtual Kinect-v1-like depth camera: analytic ray casting plus a structured-light noise
/// and missing-data model calibrated on real 7-Scenes frames (see docs/synthetic_data.md).
///
/// Camera frame: x right, y down, z forward (the convention of the real data); a pose is
/// camera-to-world, p_world = P * p_cam.

#include <pcl_dgr/synth/scene.h>

#include <Eigen/Core>

#include <cstdint>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

/// @brief Pinhole intrinsics of the rendered depth image.
struct CameraIntrinsics {
  int width = 320;
  int height = 240;
  double fx = 292.5;
  double fy = 292.5;
  double cx = 159.75;
  double cy = 119.75;

  /// @brief The Kinect v1 of 7-Scenes/3DMatch (640x480, fx = fy = 585, cx = 320, cy = 240)
  /// scaled to width x height (pixel centres kept consistent: u_full = s * u + (s - 1) / 2).
  static CameraIntrinsics kinect(int width = 320, int height = 240);
  /// @brief Image width relative to the 640-pixel sensor (noise parameters are in full-size pixels).
  double scale() const { return width / 640.0; }
};

/// @brief Noise and missing-data model of the virtual sensor. Lengths in metres, pixel sizes in
/// pixels of the full 640x480 sensor (they are rescaled to the rendered resolution).
struct SensorParams {
  bool enable_noise = true;   ///< axial, lateral, quantisation noise and the static distortion
  bool enable_dropout = true; ///< all missing-data effects (range limits still apply)
  double min_range = 0.5;
  double max_range = 3.5;
  /// Total axial standard deviation sigma(z) = a + b (z - z0)^2 + c / sqrt(z) * theta^2 / (pi/2 - theta)^2
  /// (Nguyen et al. 2012), including the quantisation below.
  double sigma_a = 0.0012;
  double sigma_b = 0.0019;
  double sigma_z0 = 0.4;
  double sigma_angle = 0.0001;
  /// Share of the axial noise variance that is spatially correlated (block matching smooths the
  /// disparity: real frames show a lag-1 correlation of 0.2-0.4 and plane residuals that grow with
  /// the patch size).
  double correlated_fraction = 0.75;
  double correlation_length_px = 24; ///< lattice spacing of the correlated noise field
  /// Share of the variance correlated over a few pixels only (the matching window); the rest,
  /// 1 - correlated_fraction - fine_fraction, is white.
  double fine_fraction = 0.2;
  double fine_length_px = 2.5;
  double lateral_sigma_px = 0.8; ///< pixel jitter of each ray (Nguyen: 0.8 px)
  /// Disparity quantisation: depth is reported on the levels z = f b / (k / subpixel).
  double baseline = 0.075;         ///< projector-camera baseline (also for the shadow)
  double disparity_focal_px = 585; ///< focal length of the full-size sensor for disparity
  double disparity_subpixel = 8;   ///< 1/8 pixel steps (0 disables quantisation)
  /// Smooth per-sensor disparity bias field (pixels RMS), fixed for a whole dataset: it does not
  /// average out when frames are fused, like the residual calibration error of a real Kinect.
  double static_distortion_px = 0.025;
  std::uint64_t sensor_seed = 0x5E115E5ull; ///< seed of the static field
  /// Missing data.
  bool projector_shadow = true;  ///< no depth where the projector (at +x baseline) is occluded
  double grazing_start_deg = 70; ///< dropout probability rises from 0 here ...
  double grazing_end_deg = 86;   ///< ... to 1 here
  double edge_dropout = 0.25;    ///< probability of losing a pixel right at a depth discontinuity ...
  double edge_width_px = 3;      ///< ... fading to 0 at this distance (full-size pixels)
  double edge_jump_rel = 0.04;   ///< a discontinuity: neighbouring depths differ by this fraction
  double flying_pixel = 0.15;    ///< probability that a kept discontinuity pixel mixes both depths
  double random_dropout = 0.002; ///< isolated missing pixels
  double hole_fraction = 0.01;   ///< frame-varying irregular blobs of missing depth (share of the image)
  double hole_size_px = 24;      ///< scale of those blobs
  double dark_dropout = 0.55;    ///< share of an IR-dark surface without depth (fixed in space)
  double right_border_px = 8;    ///< the Kinect's invalid right margin
};

/// @brief One rendered depth image (row-major, index v * width + u).
struct DepthFrame {
  int width = 0;
  int height = 0;
  std::vector<float> depth;            ///< measured depth z (m), 0 = missing
  std::vector<float> true_depth;       ///< exact depth of the (jittered) ray hit, 0 = nothing within range
  std::vector<float> cos_incidence;    ///< |cos| of the angle between ray and surface normal
  std::vector<std::int32_t> primitive; ///< hit primitive, -1 = none
  /// @brief Fraction of pixels with a measurement.
  double validFraction() const;
};

/// @brief Total axial noise sigma(z, theta) of the model (m).
double axialSigma(const SensorParams& params, double z, double incidence_rad = 0.0);

/// @brief Disparity quantisation step at depth z (m); 0 when quantisation is off.
double quantisationStep(const SensorParams& params, double z);

/// @brief Renders one depth frame. All randomness comes from counter-based draws keyed by
/// (frame_key, pixel), so the image is identical whatever the number of OpenMP threads.
/// @param camera_to_world pose of the camera (x right, y down, z forward)
DepthFrame renderDepth(const Scene& scene, const Eigen::Matrix4d& camera_to_world, const CameraIntrinsics& camera,
                       const SensorParams& params, std::uint64_t frame_key);

/// @brief Back-projects the valid pixels of a frame to 3D points in the camera frame.
std::vector<Eigen::Vector3f> backProject(const DepthFrame& frame, const CameraIntrinsics& camera);

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
