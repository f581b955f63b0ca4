#pragma once
/// @file Synthetic registration datasets: fragments fused from virtual RGB-D clips of random
/// rooms, and fragment pairs with exact ground truth and a controlled overlap distribution.
///
/// Typical in-memory use (training):
/// @code
///   pcl_dgr::synth::DatasetParams params;
///   params.num_scenes = 20;
///   params.num_pairs = 400;
///   const pcl_dgr::synth::Dataset data = pcl_dgr::synth::generateDataset(params, 42);
///   for (const auto& pair : data.pairs) {
///     const auto& src = data.fragments[pair.source].points; // source frame
///     const auto& tgt = data.fragments[pair.target].points; // target frame
///     // pair.transform maps src into the target frame: p_tgt = T * p_src
///   }
/// @endcode

#include <pcl_dgr/synth/fusion.h>
#include <pcl_dgr/synth/scene.h>
#include <pcl_dgr/synth/scene_generator.h>
#include <pcl_dgr/synth/sensor.h>
#include <pcl_dgr/synth/trajectory.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

/// @brief Version of the generator; bump when the output for a given seed changes.
inline constexpr const char* kGeneratorVersion = "1.0.0";

/// @brief Everything that defines a dataset (together with the seed).
struct DatasetParams {
  int num_scenes = 10;
  /// Fragments (clips) per scene; 0 = chosen from num_pairs and num_scenes.
  int fragments_per_scene = 0;
  int frames_per_fragment = 25;
  int num_pairs = 200;
  double min_overlap = 0.1;
  double max_overlap = 0.9;
  double bin_width = 0.1;           ///< pairs are spread evenly over bins of this width
  double overlap_threshold = 0.025; ///< a source point overlaps when a target point is this close
  /// Chance that a clip starts near an earlier clip's start (a revisit); otherwise it either
  /// continues from the previous clip's last pose or starts at a fresh random viewpoint.
  double revisit_probability = 0.65;
  double continue_probability = 0.4; ///< share of the non-revisits that continue the walk
  double revisit_max_shift = 1.5;    ///< metres, at revisit magnitude 1
  double revisit_max_turn_deg = 60;  ///< degrees, at revisit magnitude 1
  /// Tracking error of the fusion (random walk per frame, starting at zero at the reference
  /// frame): fragments are fused with slightly wrong poses, as in KinectFusion-built data.
  double drift_translation = 0.0004; ///< m per frame
  double drift_rotation_deg = 0.02;  ///< degrees per frame
  std::size_t max_points = 0;        ///< cap on points per fragment (random subset); 0 = none
  int threads = 0;                   ///< OpenMP threads; 0 = the OpenMP default
  CameraIntrinsics camera = CameraIntrinsics::kinect(320, 240);
  SensorParams sensor;
  SceneParams scene;
  TrajectoryParams trajectory;
  FusionParams fusion;
};

/// @brief One fused fragment.
struct Fragment {
  int scene = 0;                                      ///< index of the scene
  int index = 0;                                      ///< index of the fragment within its scene
  std::vector<Eigen::Vector3f> points;                ///< in the fragment frame (camera frame of its first depth frame)
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity(); ///< fragment -> world (true camera-to-world of the first frame)
  std::vector<Eigen::Matrix4d> frame_poses;           ///< true camera-to-world pose of every fused frame
  double valid_fraction = 0;                          ///< mean share of valid pixels over its frames
  std::string start_kind;                             ///< "fresh", "continue" or "revisit"
};

/// @brief One registration problem with exact ground truth.
struct FragmentPair {
  int source = 0; ///< index into Dataset::fragments
  int target = 0;
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity(); ///< p_tgt = T * p_src, T = inv(P_tgt) * P_src
  double overlap = 0; ///< share of source points within overlap_threshold of the target after T
};

/// @brief A generated dataset.
struct Dataset {
  std::vector<Scene> scenes;
  std::vector<Fragment> fragments;
  std::vector<FragmentPair> pairs;
  std::vector<double> bin_edges;       ///< overlap bins, size = bins + 1
  std::vector<int> pairs_per_bin;      ///< selected pairs per bin
  std::vector<int> candidates_per_bin; ///< candidate pairs (estimated overlap) per bin
  std::size_t candidate_pairs = 0;     ///< ordered pairs with an estimated overlap > 0
  double seconds_scenes = 0, seconds_fragments = 0, seconds_pairs = 0;
  std::vector<std::string> warnings; ///< e.g. a bin that could not be filled
};

/// @brief Progress report: stage name ("fragments", "overlaps", "pairs"), items done, items total.
/// It may be called from worker threads, but never concurrently.
using ProgressCallback = std::function<void(const std::string& stage, std::size_t done, std::size_t total)>;

/// @brief Fragments per scene used when DatasetParams::fragments_per_scene is 0.
int autoFragmentsPerScene(const DatasetParams& params);

/// @brief Plans the clips of one scene: for each fragment the true camera-to-world poses of its
/// frames and how its start was chosen. Deterministic per (seed, scene.index).
std::vector<std::vector<Eigen::Matrix4d>> planClips(const Scene& scene, const DatasetParams& params, std::uint64_t seed,
                                                    std::vector<std::string>* start_kinds = nullptr);

/// @brief Renders and fuses one fragment from the true frame poses of its clip. The noise of
/// every frame is keyed by (seed, scene, fragment, frame).
Fragment scanFragment(const Scene& scene, int fragment_index, const std::vector<Eigen::Matrix4d>& frame_poses,
                      const DatasetParams& params, std::uint64_t seed);

/// @brief All fragments of one scene (planClips + scanFragment, parallel over fragments).
std::vector<Fragment> scanFragments(const Scene& scene, const DatasetParams& params, std::uint64_t seed,
                                    const ProgressCallback& progress = {});

/// @brief Ground truth of a pair: T = inv(P_tgt) * P_src, so that p_tgt = T * p_src.
Eigen::Matrix4d relativeTransform(const Fragment& source, const Fragment& target);

/// @brief Selects pairs among all ordered fragment pairs of the same scene so that the overlaps
/// fill the bins of [min_overlap, max_overlap] evenly; fills bin statistics and warnings of `stats`.
std::vector<FragmentPair> makePairs(const std::vector<Fragment>& fragments, const DatasetParams& params,
                                    std::uint64_t seed, Dataset* stats = nullptr,
                                    const ProgressCallback& progress = {});

/// @brief The whole pipeline: scenes, fragments, pairs. Deterministic per (params, seed),
/// whatever the thread count.
Dataset generateDataset(const DatasetParams& params, std::uint64_t seed, const ProgressCallback& progress = {});

/// @brief Checks parameters; returns an empty string when they are valid, else the problem.
std::string validate(const DatasetParams& params);

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
