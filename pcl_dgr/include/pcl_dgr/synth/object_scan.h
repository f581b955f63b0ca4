#pragma once
/// @file Synthetic OBJECT scans: small statue-like objects (largest extent 0.1-0.6 m) made of
/// analytic primitives, scanned from a ring of views around them (as a turntable or a range
/// scanner scans a statue, like the Stanford bunny scans), with view pairs of exact ground truth.
///
/// The Kinect-like sensor model of sensor.h is calibrated for 0.5-3.5 m, so an object is built
/// and scanned at a "sensor scale" (largest extent `build_size`, about 0.7 m, camera 1-2.2 m
/// away), and every output coordinate (points, pose translations) is then multiplied by
/// scale = drawn size / build_size. Noise, spacing and holes therefore scale with the object, as
/// they would for a scanner whose working range matches the object.
///
/// @code
///   pcl_dgr::synth::ObjectScanParams params;
///   params.num_objects = 6;
///   params.num_pairs = 60;
///   const pcl_dgr::synth::ObjectScanDataset data = pcl_dgr::synth::generateObjectScans(params, 5);
///   for (const auto& pair : data.pairs) {
///     const auto& src = data.views[pair.source].points; // source view's camera frame
///     const auto& tgt = data.views[pair.target].points; // target view's camera frame
///     // p_tgt = pair.transform * p_src
///   }
/// @endcode

#include <pcl_dgr/synth/dataset.h>
#include <pcl_dgr/synth/scene.h>
#include <pcl_dgr/synth/sensor.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

/// @brief Version of the object-scan generator; bump when the output for a given seed changes.
inline constexpr const char* kObjectScanVersion = "1.2.0";

/// @brief Everything that defines an object-scan dataset (together with the seed).
struct ObjectScanParams {
  int num_objects = 6;            ///< objects (scenes), each scanned from its own ring of views
  int views_per_object = 8;       ///< a ring: random start yaw, then every 360 / views deg
  double min_elevation_deg = -10; ///< camera elevation above the object's centre, drawn per view
  double max_elevation_deg = 45;
  /// The camera distance is drawn so that the object's largest extent spans this share of the
  /// image height (the smaller image side).
  double min_fill = 0.4;
  double max_fill = 0.8;
  double min_size = 0.1; ///< largest extent of an object (m), log-uniform in [min, max]
  double max_size = 0.6;
  double build_size = 0.7; ///< largest extent at which objects are built and scanned (m)
  int num_pairs = 60;
  double min_overlap = 0.3;
  double max_overlap = 0.95;
  double bin_width = 0.1; ///< pairs are spread evenly over bins of about this width
  /// Overlap threshold in units of the median nearest-neighbour spacing of the views (measured
  /// at build scale over all views, then scaled with each object).
  double overlap_threshold_spacings = 2.5;
  /// Depth frames per view: 1 = one raw range image (like the bunny scans); 2-3 = frames
  /// with a small camera jitter, fused by voxel averaging at `fusion_voxel` (build scale).
  int frames_per_view = 1;
  double frame_jitter = 0.002; ///< camera position jitter of the extra frames (m, build scale)
  /// m, build scale: about the pixel footprint at 1.5 m (2.6 mm), so the fused view keeps
  /// roughly one scan's density and its points average 2-3 measurements.
  double fusion_voxel = 0.003;
  std::size_t min_points = 1000; ///< views with fewer points are dropped
  /// Relief bumps per object (half-sunk ellipsoids 1.5-6 % of its extent): curvature detail at
  /// the scale of the descriptors, as real statues have.
  int min_relief = 15;
  int max_relief = 50;
  /// The Kinect model's noise (axial, lateral, static distortion) times a factor drawn per object,
  /// log-uniform in [min, max]: object scanners are several times more precise relative to the
  /// object than a Kinect relative to a room (1 = the Kinect's).
  double min_noise_scale = 0.15;
  double max_noise_scale = 0.6;
  /// Objects in clutter (0: off). Each pair's target becomes a wider view of the object standing
  /// on a table among this many other objects, as PCL's tutorial finds a statue in a cluttered
  /// scene. The camera of the cluttered view looks along the same ray as the object's view, from
  /// `min_pullback`-`max_pullback` times as far. The source becomes a model of the object: its
  /// view fused with the `model_views` - 1 nearest views of the ring (1: the view alone).
  int clutter_objects = 0;
  int model_views = 3;
  double min_pullback = 1.3;
  double max_pullback = 2.0;
  bool noise = true; ///< sensor noise and missing data (false: exact depth)
  int threads = 0;   ///< OpenMP threads; 0 = the OpenMP default
  /// 640x480, the full Kinect resolution: 20k-40k points per view, like a bunny scan.
  CameraIntrinsics camera = CameraIntrinsics::kinect(640, 480);
  SensorParams sensor;
};

/// @brief Checks parameters; returns an empty string when they are valid, else the problems.
std::string validate(const ObjectScanParams& params);

/// @brief One generated object and what was measured on its views.
struct ScannedObject {
  Scene scene; ///< analytic geometry at BUILD scale, centred on the origin, z up
  /// With ObjectScanParams::clutter_objects: the object on a table among other objects (build scale).
  Scene cluttered;
  std::string kind;       ///< "statue", "vessel" or "gadget"
  int parts = 0;          ///< primitives of the shape (with the plinth or disc), relief excluded
  double noise_scale = 1; ///< the sensor noise factor of its views (ObjectScanParams::min_noise_scale)
  int relief = 0;         ///< small ellipsoids on the parts' surfaces (ObjectScanParams::min_relief)
  bool plinth = false;    ///< stands on a plinth (or a thin turntable disc)
  double size = 0;        ///< drawn largest extent (m): the output scale
  double scale = 1;       ///< size / build_size; multiply build-scale lengths by this
  Eigen::Vector3d extent = Eigen::Vector3d::Zero(); ///< bounding box at output scale (m)
  int views = 0;                                    ///< views kept
  int dropped_views = 0;                            ///< views with fewer than min_points points
  int cluttered_views = 0;                          ///< cluttered views (numbered after the object's own views)
  int models = 0;                                   ///< fused models of clutter pairs' sources (numbered after those)
  double spacing = 0;                               ///< median nearest-neighbour spacing of its views (m, output scale)
  double overlap_threshold = 0;                     ///< threshold of its pairs' overlaps (m, output scale)
};

/// @brief A generated object-scan dataset. Views are Fragment records (scene = object index,
/// index = view index within the object, pose = camera-to-world at OUTPUT scale, points in the
/// view's camera frame at output scale), so the writers of the room datasets apply.
struct ObjectScanDataset {
  std::vector<ScannedObject> objects;
  std::vector<Fragment> views;
  /// p_tgt = T p_src, T = inv(P_tgt) * P_src. With clutter the target is the cluttered view of
  /// the view the pair was chosen with, and `overlap` is that of the two object views.
  std::vector<FragmentPair> pairs;
  std::vector<double> bin_edges; ///< overlap bins, size = bins + 1
  std::vector<int> pairs_per_bin;
  std::vector<int> candidates_per_bin;
  double spacing_build = 0;   ///< median NN spacing of all views at build scale (m)
  double threshold_build = 0; ///< overlap threshold at build scale (m)
  double seconds_objects = 0, seconds_views = 0, seconds_pairs = 0;
  std::vector<std::string> warnings;
};

/// @brief Builds object `index` of a seed at build scale (largest extent params.build_size,
/// centred on the origin). Deterministic per (seed, index).
ScannedObject makeObject(const ObjectScanParams& params, std::uint64_t seed, int index);

/// @brief The object of makeObject() on a table among params.clutter_objects other objects (build
/// scale, the object where makeObject() put it). Deterministic per (seed, index).
Scene makeClutteredScene(const ScannedObject& object, const ObjectScanParams& params, std::uint64_t seed, int index);

/// @brief Camera-to-world poses (build scale) of the ring of views around an object.
std::vector<Eigen::Matrix4d> planObjectViews(const ScannedObject& object, const ObjectScanParams& params,
                                             std::uint64_t seed, int index);

/// @brief Median distance from a point to its nearest other point, estimated on up to `samples`
/// evenly strided points (exact nearest neighbours). 0 for fewer than two points.
double medianSpacing(const std::vector<Eigen::Vector3f>& points, std::size_t samples = 400);

/// @brief The whole pipeline: objects, views, pairs. Deterministic per (params, seed), whatever
/// the thread count.
ObjectScanDataset generateObjectScans(const ObjectScanParams& params, std::uint64_t seed,
                                      const ProgressCallback& progress = {});

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
