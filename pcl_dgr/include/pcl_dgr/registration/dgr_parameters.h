#pragma once
/// @file Parameters of the DGR pipeline and the indoor/outdoor presets.

#include <pcl_dgr/core/dgr_solver.h>
#include <pcl_dgr/core/registration_confidence.h>
#include <pcl_dgr/frontend/front_end.h>

#include <cstdint>
#include <string>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {

/// @brief The estimator used when the weights say too few correspondences are valid.
enum class SafeguardMethod {
  /// RANSAC on the putative correspondences, its samples drawn guided by the network's weights
  /// (with a uniform share) and its hypotheses scored by inliers and the weight they gather,
  /// stopped by a confidence criterion (default; docs/design_decisions.md).
  GuidedRansac,
  /// The reference's safeguard: RANSAC with 80 000 uniformly drawn hypotheses.
  CorrespondenceRansac,
  /// pcl::SampleConsensusPrerejective on the voxelised clouds and their features, with the
  /// sampling settings below (iterations, samples, correspondence randomness, similarity, inlier
  /// threshold and fraction). It draws from the process-wide rand(), which pcl_dgr does not
  /// reseed: not deterministic per seed. Needs PointSource == PointTarget.
  Prerejective
};

const char* toString(SafeguardMethod method);

/// @brief The front end: how the working voxel is chosen, the voxels, normals, FPFH and matching.
struct FrontEndParameters {
  /// With voxel_size 0: the voxel resolves the smaller cloud by at least this many voxels across
  /// its size (and is never finer than the coarser cloud's point spacing).
  double automatic_voxels_across = 50.0;
  /// The automatic voxel (voxel_size = 0) is moved onto the learned weighting's training voxel
  /// when within this factor of it, and a caller's voxel finer than the automatic one by more
  /// than this factor is refined from it (coarse_to_fine).
  double max_voxel_ratio = 1.5;
  /// Below the automatic voxel / max_voxel_ratio (the voxel read off the clouds: 5 cm for rooms),
  /// find the pose at the automatic voxel (features, matching, weights, solver, ICP, confidence
  /// there) and refine it by ICP on the clouds voxelised at voxel_size, halving the voxel from one
  /// ICP level to the next, instead of an unguided safeguard on the fine voxels (benchmarks/README.md "Fine
  /// voxels"). Needs `front_end.downsample` and `icp.enabled`; used only when both clouds keep at least
  /// `front_end.coarse_min_points` voxels at the coarse size.
  bool coarse_to_fine = true;
  int coarse_min_points = 1000;
  /// Downsample the inputs (first point per voxel). Turn off only for clouds that are already
  /// voxelised at voxel_size and must be used point for point (benchmarks feeding every method
  /// the same points); non-finite points are still dropped.
  bool downsample = true;
  /// What describes the voxels when the caller gives no features: FPFH, or FCGF from the model
  /// shipped in the library (or PairContext::fcgf).
  frontend::Descriptor descriptor = frontend::Descriptor::Fpfh;
  double normal_radius_factor = 2.0;  ///< normals radius = factor x voxel (0.10 m indoors)
  double feature_radius_factor = 5.0; ///< FPFH radius = factor x voxel (0.25 m indoors)
  /// How normal signs are decided for FPFH; the default does not depend on the frame of the clouds.
  frontend::NormalOrientation normal_orientation = frontend::NormalOrientation::Neighbourhood;
  /// Use the normals of point types that have them (as given) instead of estimating them.
  bool use_input_normals = false;
  bool mutual_filter = false; ///< reference: one-directional nearest neighbour
  /// Exact brute force up to 9e8 source x target descriptors, FLANN's k-d tree with an error
  /// bound above (Auto); or one of them always ("brute_force", "kdtree" exact, "approximate_kdtree").
  frontend::MatchSearch match_search = frontend::MatchSearch::Auto;
  /// The approximate search's bound: squared distance within (1 + eps) of the nearest.
  double match_approximate_eps = 2.0;
  /// Match no voxel of each cloud's dominant plane (frontend/dominant_plane.h): on LiDAR scans the
  /// ground's descriptors describe the sensor's ring pattern, and their matches agree on the pose
  /// that puts one sensor onto the other. The plane's voxels still count everywhere else. On in
  /// the outdoor preset; off elsewhere (a room's floor and walls carry no ring pattern).
  bool exclude_dominant_plane = false;
  double dominant_plane_distance_factor = 1.0; ///< x voxel: the plane's thickness either side
};

/// @brief The learned weighting: where the network is used, and what its weights decide.
struct WeightingParameters {
  /// The network sees integer voxel coordinates, so what it knows is not metres but how many
  /// voxels a cloud spans: it is used when the smaller cloud's voxels span between these many
  /// voxels across (DGRResult::voxels_across); outside it the safeguard decides unguided, and
  /// getResult().message says so. Its training clouds span about 35-50; on synthetic rooms at
  /// 70-117 voxels across it still guides the safeguard to more right poses in a fifth of the
  /// time of the unguided one, and on the real street scan at 102 it decides
  /// (benchmarks/results/network_gate); below 15 it guides to fewer right poses than the
  /// unguided safeguard (benchmarks/results/network_gate_coarse).
  double network_min_voxels_across = 15.0;
  double network_max_voxels_across = 150.0;
  /// When the weights say too few correspondences are valid: then the safeguard decides.
  core::SafeguardPolicy policy;
};

/// @brief The safeguard: the estimator used when the weights say too few correspondences are valid.
struct SafeguardParameters {
  bool enabled = true;
  SafeguardMethod method = SafeguardMethod::GuidedRansac;
  /// Check a weakly supported DGR pose against the safeguard (see core::DgrSolverOptions; 0: off,
  /// the reference).
  double verify_inlier_fraction = 0.05;
  int min_inliers = 10;
  /// The safeguard draws each sampled correspondence among the k nearest target descriptors of
  /// its source point (SampleConsensusPrerejective's correspondence randomness); 1: the nearest.
  int correspondence_randomness = 1;
  /// With correspondence_randomness > 1: the hypothesis budget is split over this many
  /// independent restarts, and the restart whose pose lands the most source voxels within the
  /// inlier threshold of the target wins (SampleConsensusPrerejective's ranking).
  int restarts = 8;

  /// Correspondence RANSAC (and the hypothesis cap of every method).
  struct Ransac {
    int max_hypotheses = 80000; ///< reference: exactly 80 000
    int sample_size = 4;
    double edge_length_similarity = 0.0;
    double confidence = 1.0; ///< uniform safeguard: 1 = all hypotheses (the reference)
    bool refine_on_inliers = false;
  } ransac;

  /// Guided RANSAC (the threshold and the hypothesis cap are the ones above).
  struct Guided {
    int sample_size = 3;         ///< minimal samples: the weighted draws are inliers far more often
    double confidence = 0.999;   ///< stop once a better pose is this unlikely to be missed
    double uniform_share = 0.25; ///< share of uniformly drawn samples
    double weight_score = 1.0;   ///< score = inliers + this x their summed weight
    int min_hypotheses = 1000;
  } guided;

  /// Compatibility consensus challenges the safeguard's pose (core::DgrSolverOptions::compatibility_consensus;
  /// off by default, see there).
  struct Compatibility {
    bool enabled = false;
    int candidates = 1000; ///< correspondences in the compatibility graph (cost quadratic)
    int seeds = 100;
    int group_size = 30;
    /// x voxel (0: the inlier threshold); looser lets chance pairs drown the inliers
    double tolerance_factor = 1.0;
  } compatibility;
  /// With `alternatives` > 0 (and correspondence_randomness 1): that many further RANSAC searches,
  /// each on the correspondences no earlier pose explains, and the pose that lands the most source
  /// voxels on the target wins (core::disjointConsensusSafeguard). For scenes that repeat
  /// themselves, where the largest consistent group of matches is often a flipped or shifted copy
  /// of the scene: on in the outdoor preset (streets), off elsewhere.
  struct DisjointConsensus {
    int alternatives = 0;
    int icp_iterations = 3; ///< ICP on each pose before it is ranked (0: ranked as RANSAC left it)
  } disjoint_consensus;
  /// When the pose found is not trusted (confidence below min_confidence, and no caller's inlier
  /// fraction decides): this many more poses from disjoint consensus sets (the matches no earlier
  /// pose explains), each refined by the final ICP and scored by the confidence model; the most
  /// trusted replaces the pose when its log-odds exceed the pose's by min_log_odds_gain. On the
  /// synthetic rooms at 10-30 % overlap 82 -> 90 of 160 right, on synthetic streets 73 -> 79 of 100,
  /// none wrong converged (benchmarks/README.md, "Second opinion"). 0: off.
  struct SecondOpinion {
    int alternatives = 3;
    int hypotheses = 10000; ///< RANSAC hypotheses per further search
    /// A margin, so that a pose and an alternative the model cannot tell apart stay as they were.
    double min_log_odds_gain = 2.0;
    /// A further pose is refined and ranked only if, as its search left it, its log-odds are
    /// within this of what it would need (the pose's + min_log_odds_gain); the others are dropped
    /// unrefined. On the second-opinion benchmark no pose that went on to replace one started more
    /// than 2.1 below, and the refinement of those dropped at 4 was half the ICP
    /// (benchmarks/README.md, "Second opinion"). Infinity: every pose is refined (the outdoor
    /// preset, where a street's rough poses gain far more in their ICP).
    double screen_log_odds = 4.0;
    /// One more pose, from compatibility consensus (safeguard.compatibility's settings), screened,
    /// refined and judged as the others. On in the outdoor preset: on synthetic streets 79 -> 81
    /// of 100 right (seed 9001) and 169 -> 173 of 200 (seed 4242), none more wrong converged; on
    /// rooms and objects it changed no count and cost 10-20 % (benchmarks/README.md, "Second opinion").
    bool compatibility = false;
    /// The confidence a replacing pose needs to be reported converged (when above the usual
    /// threshold): the best of several candidates is likelier to be a confident wrong one than a
    /// single pose is (on synthetic rooms, a wrong pose at 0.91 was the most trusted of four).
    double min_confidence = 0.95;
  } second_opinion;
};

/// @brief The DGR path after the weighted Procrustes fit: consensus and robust refinement.
struct RefinementParameters {
  /// Weighted-consensus hypotheses beside the weighted Procrustes fit (0: the reference).
  int consensus_hypotheses = 100;
  bool enabled = true;
  double quantization_factor = 2.0; ///< q = factor x voxel (reference: 2)
  core::RefinementOptions options;  ///< quantization_size follows the factor (validate() refuses another)
};

/// @brief The final ICP, on as in the reference: without it the recall on the redkitchen pairs with
/// random rotations drops from 100 % to 88.9 % (docs/design_decisions.md).
struct IcpParameters {
  bool enabled = true;
  double distance_factor = 2.0; ///< max correspondence distance = factor x voxel
  int max_iterations = 30;
  /// coarse_to_fine's ICP levels also stop once an iteration moves no point by more than this x
  /// the level's voxel: point-to-point ICP on a fine scan creeps on by tens of micrometres per
  /// iteration to the last of its iterations (RMSE changing by under 0.1 %).
  double fine_min_motion_factor = 0.01;
};

/// @brief When hasConverged() vouches for the pose.
struct ConfidenceParameters {
  /// For poses the network weighed, on clouds at least min_voxels_across voxels across.
  core::ConfidenceModel model = core::ConfidenceModel::defaultModel();
  /// 0.80: the lowest threshold at which the calibration set's converged poses at 10-50 % overlap
  /// are at least 97 % right (cross-validated over rooms, objects, objects in clutter and the bunny
  /// scans, each at the voxel read off it; scripts/calibrate_confidence.sh, benchmarks/README.md "Every scale"). A
  /// wrong pose reported as converged corrupts a map silently; a right one not trusted costs a retry.
  double min_confidence = 0.80;
  /// For every other pose: no weights (the network outside its gate, or no weighting stage), or a
  /// coarser cloud. Calibrated apart because there the same measurements mean something else: the
  /// default model, fitted where weights exist, reads an absent weight sum as strong evidence, and
  /// on clouds 10-25 voxels across it reported wrong poses as converged
  /// (benchmarks/results/confidence_domain).
  core::ConfidenceModel out_of_domain_model = core::ConfidenceModel::outOfDomainModel();
  /// min_confidence for poses scored by out_of_domain_model: 0.96, the lowest threshold at which
  /// every kind of its calibration set (rooms, objects, objects in clutter, bunny scans) is at
  /// least 95 % right among converged, cross-validated (scripts/fit_confidence.py). The weaker
  /// evidence there separates less sharply: at 0.80 objects in clutter were 89 % right.
  double out_of_domain_min_confidence = 0.96;
  /// The smallest extent, in voxels, of the clouds `model` was calibrated on (33-57).
  double min_voxels_across = 30.0;
  /// When > 0, the caller's acceptance rule replaces the confidence (SampleConsensusPrerejective's
  /// inlier fraction): hasConverged() needs this fraction of the (indexed) source points within
  /// the inlier threshold of the target under the pose (and still min_support_inliers and a
  /// determined geometry).
  double inlier_fraction = 0.0;
  /// hasConverged() needs at least this many correspondences within the threshold under the pose:
  /// a pose supported by a handful of voxels is not evidence, whatever the ratios say.
  int min_support_inliers = 30;
  /// hasConverged() needs both clouds to keep at least this many voxels where the pose is found:
  /// on fewer, the inlier threshold (2 voxels) spans the object and any pose gathers "inliers".
  int min_support_voxels = 100;
};

/// @brief Every setting of pcl::DGRRegistration, grouped by the stage that reads it. Distances are
/// given as multiples of `voxel_size`, so the voxel size enters in one place and every radius
/// follows it.
struct DGRParameters {
  /// Voxel size of the downsampling (metres); also the unit of the network's 6D coordinates.
  /// 0: read off the clouds at align() (frontend::chooseVoxelSize(); automatic()).
  double voxel_size = 0.05;
  /// Inlier threshold in metres (setMaxCorrespondenceDistance()): the safeguard's, and that of
  /// getInliers() and confidence.inlier_fraction. 0: inlier_threshold_factor x voxel.
  double inlier_threshold = 0.0;
  double inlier_threshold_factor = 2.0; ///< (reference: 2)
  /// Seed of every random choice (RANSAC samples, prerejective's rand()).
  std::uint64_t seed = 0;
  /// OpenMP threads for the pipeline (0: leave the process setting).
  int threads = 0;

  FrontEndParameters front_end;
  WeightingParameters weighting;
  SafeguardParameters safeguard;
  RefinementParameters refinement;
  IcpParameters icp;
  ConfidenceParameters confidence;

  /// @brief Indoor RGB-D fragments (3DMatch-like): 5 cm voxels.
  static DGRParameters indoor();
  /// @brief The indoor settings with the voxel size read off the clouds at align() (voxel_size 0)
  /// and a final ICP of up to 100 iterations: pcl::DGRRegistration's default.
  static DGRParameters automatic();
  /// @brief Outdoor LiDAR scans (KITTI-like): 30 cm voxels, the dominant plane (the ground) kept out
  /// of matching, the disjoint-consensus safeguard for streets that repeat themselves, and the
  /// confidence calibrated on streets (min_confidence 0.90).
  static DGRParameters outdoor();
  /// @brief The indoor settings at another voxel size (every distance follows it).
  static DGRParameters forVoxelSize(double voxel_size);
  /// @brief Preset by name: "indoor", "outdoor" or "automatic". @throws std::invalid_argument otherwise.
  static DGRParameters preset(const std::string& name);

  /// @brief The inlier threshold in metres at `voxel` (inlier_threshold, or the factor x voxel).
  double inlierThreshold(double voxel) const
  {
    return inlier_threshold > 0.0 ? inlier_threshold : inlier_threshold_factor * voxel;
  }
  /// @brief Points per hypothesis of the safeguard that safeguard_method selects.
  int safeguardSampleSize() const;

  /// @brief The front end's options (voxel, FPFH radii, matching), shared with training.
  frontend::FrontEndOptions frontEndOptions() const;

  /// @brief The core solver's options with every distance resolved from the voxel size.
  core::DgrSolverOptions solverOptions() const;

  /// @brief Empty if the parameters are usable, else a description of the first problem.
  std::string validate() const;
};

} // namespace pcl_dgr

PCL_DGR_API_END
