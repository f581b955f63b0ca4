#pragma once
/// @file Scan sequences for multi-way registration benchmarks: one continuous hand-held camera
/// trajectory per room that walks a closed loop more than once (so late fragments revisit the
/// places of early ones: loop closures), cut into consecutive fragments with exact poses. This is
/// how Augmented ICL-NUIM was made (Choi et al., CVPR 2015).
///
/// @code
///   pcl_dgr::synth::SequenceParams params;          // 30 fragments of 25 frames, 1.5 loops
///   const pcl_dgr::synth::Sequence seq = pcl_dgr::synth::generateSequence(params, 9090, 0);
///   for (const auto& pair : seq.pairs) {            // every i < j with overlap >= 0.3
///     const auto& frag_i = seq.fragments[pair.target].points; // i = pair.target
///     const auto& frag_j = seq.fragments[pair.source].points; // j = pair.source
///     // p_i = pair.transform * p_j: the T_ij of a 3DMatch gt.log entry "i j M"
///   }
/// @endcode

#include <pcl_dgr/synth/dataset.h>
#include <pcl_dgr/synth/scene.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

/// @brief Everything that defines the sequence of one room (together with the seed and the
/// room index).
struct SequenceParams {
  int fragments = 30;           ///< fragments of the sequence (consecutive pieces of the trajectory)
  int frames_per_fragment = 25; ///< consecutive depth frames fused into each fragment
  /// How many times the closed loop is walked. Above 1, the last (loops - 1) / loops of the
  /// fragments revisit the places of the first ones.
  double loops = 1.5;
  double pair_min_overlap = 0.3; ///< Sequence::pairs holds every pair i < j with at least this overlap
  /// Camera, sensor, rooms, fusion, tracking drift, point cap, overlap distance (overlap_threshold),
  /// threads and the camera motion (trajectory: heights, clearance, view checks, speeds, tremor).
  /// The pair-selection fields (num_scenes, fragments_per_scene, frames_per_fragment, num_pairs,
  /// min/max_overlap, bin_width, revisit_*, continue_probability) are not used.
  DatasetParams base;
};

/// @brief How the frames of a planned trajectory fare in the view checks of trajectory.h.
struct SequenceViewStats {
  std::size_t frames = 0;
  /// Pass acceptableView() with base.trajectory, the clearance lowered to 0.8 x clearance (the
  /// margin makeClip keeps): the checks of a clip's start view.
  std::size_t full = 0;
  std::size_t relaxed = 0; ///< pass only relaxedViewChecks(base.trajectory)
  std::size_t failing = 0; ///< pass neither
};

/// @brief The scan sequence of one room.
struct Sequence {
  Scene scene; ///< the analytic room (ground-truth geometry)
  /// The fragments in trajectory order: fragments[k].index == k, fragments[k].frame_poses are
  /// frames k*K .. k*K + K-1 of the trajectory, and pose is the fragment-to-world pose (the true
  /// pose of its first frame). start_kind is "sequence".
  std::vector<Fragment> fragments;
  /// Every pair i < j whose overlap is at least SequenceParams::pair_min_overlap, sorted by (i, j).
  /// target = i, source = j, transform = T_ij = inv(P_i) * P_j, so p_i = T_ij * p_j (the 3DMatch
  /// gt.log convention and the one of Dataset::pairs); overlap = share of the points of j within
  /// base.overlap_threshold of a point of i after T_ij (the definition makePairs uses).
  std::vector<FragmentPair> pairs;
  /// Overlap of fragment k+1 onto fragment k (same definition), for k = 0 .. fragments - 2,
  /// whether or not the pair reaches pair_min_overlap.
  std::vector<double> consecutive_overlaps;
  /// A pair (i, j) counts as a loop closure when j - i >= this: the camera has turned away for at
  /// least half a loop between the two fragments, so their overlap comes from the revisit.
  int loop_closure_gap = 2;
  SequenceViewStats view_stats; ///< how the frames fare in the view checks (see planSequence)
  double seconds_plan = 0, seconds_fragments = 0, seconds_pairs = 0;
  std::vector<std::string> warnings;
};

/// @brief Plans the continuous trajectory of one room: fragments * frames_per_fragment true
/// camera-to-world poses, in order, at the frame interval of the dataset clips
/// (trajectory.clip_duration / (frames_per_fragment - 1)).
///
/// The camera walks an ellipse in the free space of the room `loops` times, so that later
/// fragments revisit the places of earlier ones. Of up to 20 ellipses (5 centres, 4 sizes; the
/// walking speed stays below about 2 x trajectory.speed), the one is taken whose smooth path
/// passes the view checks most often. Its 24 waypoints (eye: bent around and raised over furniture; gaze: 18
/// yaws x 3 pitches) are chosen by dynamic programming so that the views pass acceptableView()
/// with base.trajectory where any can, while the gaze turns with the loop (outward at the
/// walls or inward across the room) and changes smoothly. Each pass jitters the waypoints a
/// little; the frames follow a Catmull-Rom curve through them, timed by the walk or turn each
/// segment needs. Where the curve still fails even relaxedViewChecks(), the gaze is turned away
/// by a smooth bump. Hand-held motion (slowly varying offsets of position and gaze, roll drift,
/// tremor, like makeClip's) comes on top and is faded out around frames where it would fail a
/// check that the curve passes. Rooms with few objects cannot be looped with every view on
/// furniture: `stats` tells how many frames pass the full checks, only the relaxed ones, or
/// neither. Deterministic per (params, seed, scene.index).
/// @throws std::runtime_error when no loop fits in the room (too full).
std::vector<Eigen::Matrix4d> planSequence(const Scene& scene, const SequenceParams& params, std::uint64_t seed,
                                          SequenceViewStats* stats = nullptr);

/// @brief The whole sequence of room `scene_index` (the room SceneGenerator(base.scene, seed)
/// makes for that index, i.e. the same room as scene `scene_index` of generateDataset with that
/// seed): trajectory, fragments (rendered and fused like the dataset fragments: same sensor
/// model and tracking drift, with noise streams of their own), overlaps and pairs.
/// Deterministic per (params, seed, scene_index), whatever the thread count.
/// Progress stages: "trajectory", "fragments", "overlaps".
Sequence generateSequence(const SequenceParams& params, std::uint64_t seed, int scene_index,
                          const ProgressCallback& progress = {});

/// @brief Checks parameters; returns an empty string when they are valid, else the problem.
std::string validate(const SequenceParams& params);

/// @brief Pose of fragment k relative to the first fragment, inv(P_0) * P_k (relativeTransform),
/// so p_0 = result * p_k; exactly the identity for k = 0.
Eigen::Matrix4d poseInFirstFragment(const Sequence& sequence, int k);

/// @brief Number of pairs with j - i >= loop_closure_gap.
int countLoopClosures(const Sequence& sequence);

/// @brief gt.log text (3DMatch/Redwood format): per pair "i j M" then the 4x4 T_ij, p_i = T_ij p_j.
std::string gtLogText(const Sequence& sequence);

/// @brief gt_overlap.log text (the format of 3DMatch's gt_overlap.log): "i,j,overlap" per pair.
std::string overlapLogText(const Sequence& sequence);

/// @brief trajectory.log text (Open3D's .log trajectory format): per fragment "k k M" then the
/// 4x4 poseInFirstFragment(k).
std::string trajectoryLogText(const Sequence& sequence);

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
