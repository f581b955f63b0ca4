#include <pcl_dgr/registration/dgr_parameters.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace pcl_dgr {

const char* toString(SafeguardMethod method)
{
  switch (method) {
  case SafeguardMethod::GuidedRansac: return "guided_ransac";
  case SafeguardMethod::CorrespondenceRansac: return "correspondence_ransac";
  case SafeguardMethod::Prerejective: return "prerejective";
  }
  return "unknown";
}

DGRParameters DGRParameters::indoor()
{
  DGRParameters p;
  p.voxel_size = 0.05;
  return p;
}

DGRParameters DGRParameters::automatic()
{
  DGRParameters p = indoor();
  p.voxel_size = 0.0;
  // At a scale the presets were not tuned for the final ICP may need more than the reference's 30
  // iterations (a near-symmetric object turns slowly about its axis); it still stops once the
  // fitness and RMSE settle.
  p.icp.max_iterations = 100;
  return p;
}

int DGRParameters::safeguardSampleSize() const
{
  switch (safeguard.method) {
  case SafeguardMethod::GuidedRansac: return safeguard.guided.sample_size;
  case SafeguardMethod::CorrespondenceRansac: return safeguard.ransac.sample_size;
  case SafeguardMethod::Prerejective: return safeguard.ransac.sample_size;
  }
  return safeguard.ransac.sample_size;
}

DGRParameters DGRParameters::outdoor()
{
  DGRParameters p;
  p.voxel_size = 0.30;
  p.front_end.exclude_dominant_plane = true;
  // Streets repeat themselves (benchmarks/results/outdoor): the largest group of matches is often
  // the street turned end for end or moved along itself, so three more groups are searched and
  // ranked by the voxels they land; the first search draws at least 5 000 hypotheses, as each
  // further one draws as many as the first (1 000: recall 70 % instead of 74 %).
  p.safeguard.disjoint_consensus.alternatives = 3;
  p.safeguard.disjoint_consensus.icp_iterations = 3;
  p.safeguard.guided.min_hypotheses = 5000;
  // A street's poses from a search are rough at 30 cm: its ICP lifted some that went on to win
  // by 18-26 in log-odds, so the second opinion refines every pose (screen_log_odds 4 lost one
  // right pose of 100 on the synthetic streets).
  p.safeguard.second_opinion.screen_log_odds = std::numeric_limits<double>::infinity();
  // Pairs of matches that keep their distances find some true groups the searches miss: with one
  // compatibility-consensus pose more, 79 -> 81 of 100 right (seed 9001), 169 -> 173 of 200.
  p.safeguard.second_opinion.compatibility = true;
  // Calibrated on streets (core::ConfidenceModel::outdoorModel()); 0.90: on held-out streets the
  // converged poses were 95 % right, the others all within 0.65 m (benchmarks/results/outdoor).
  p.confidence.model = core::ConfidenceModel::outdoorModel();
  p.confidence.min_confidence = 0.90;
  return p;
}

DGRParameters DGRParameters::forVoxelSize(double voxel_size)
{
  DGRParameters p = indoor();
  p.voxel_size = voxel_size;
  return p;
}

DGRParameters DGRParameters::preset(const std::string& name)
{
  if (name == "indoor")
    return indoor();
  if (name == "outdoor")
    return outdoor();
  if (name == "automatic")
    return automatic();
  throw std::invalid_argument("unknown preset '" + name + "' (expected 'indoor', 'outdoor' or 'automatic')");
}

frontend::FrontEndOptions DGRParameters::frontEndOptions() const
{
  frontend::FrontEndOptions o;
  o.voxel_size = voxel_size;
  o.descriptor = front_end.descriptor;
  o.normal_radius_factor = front_end.normal_radius_factor;
  o.feature_radius_factor = front_end.feature_radius_factor;
  o.downsample = front_end.downsample;
  o.orientation = front_end.normal_orientation;
  o.use_input_normals = front_end.use_input_normals;
  o.mutual = front_end.mutual_filter;
  o.match_search = front_end.match_search;
  o.match_approximate_eps = static_cast<float>(front_end.match_approximate_eps);
  o.exclude_dominant_plane = front_end.exclude_dominant_plane;
  o.dominant_plane_distance_factor = front_end.dominant_plane_distance_factor;
  o.threads = threads > 0 ? static_cast<unsigned>(threads) : 0u;
  return o;
}

core::DgrSolverOptions DGRParameters::solverOptions() const
{
  core::DgrSolverOptions o;
  o.policy = weighting.policy;
  o.use_safeguard = safeguard.enabled;
  o.min_safeguard_inliers = safeguard.min_inliers;
  o.use_refinement = refinement.enabled;
  o.consensus_hypotheses = refinement.consensus_hypotheses;
  o.verify_inlier_fraction = safeguard.verify_inlier_fraction;
  o.consensus_threshold = inlier_threshold_factor * voxel_size;
  o.refinement = refinement.options;
  o.refinement.quantization_size = refinement.quantization_factor * voxel_size;
  o.ransac.inlier_threshold = inlierThreshold(voxel_size);
  o.ransac.max_hypotheses = safeguard.ransac.max_hypotheses;
  o.ransac.sample_size = safeguard.ransac.sample_size;
  o.ransac.edge_length_similarity = safeguard.ransac.edge_length_similarity;
  o.ransac.confidence = safeguard.ransac.confidence;
  o.ransac.refine_on_inliers = safeguard.ransac.refine_on_inliers;
  o.ransac.seed = seed;
  o.guided_safeguard = safeguard.method == SafeguardMethod::GuidedRansac;
  if (o.guided_safeguard) {
    o.ransac.sample_size = safeguard.guided.sample_size;
    o.ransac.confidence = safeguard.guided.confidence;
    o.ransac.uniform_share = safeguard.guided.uniform_share;
    o.ransac.weight_score = safeguard.guided.weight_score;
    o.ransac.min_hypotheses = safeguard.guided.min_hypotheses;
  }
  o.compatibility_consensus = safeguard.compatibility.enabled;
  o.compatibility.inlier_threshold = o.ransac.inlier_threshold;
  o.compatibility.max_candidates = safeguard.compatibility.candidates;
  o.compatibility.max_seeds = safeguard.compatibility.seeds;
  o.compatibility.group_size = safeguard.compatibility.group_size;
  o.compatibility.compatibility_tolerance = safeguard.compatibility.tolerance_factor * voxel_size;
  return o;
}

std::string DGRParameters::validate() const
{
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (refinement.options.quantization_size != core::RefinementOptions{}.quantization_size)
    return "refinement.options.quantization_size follows the voxel: set refinement.quantization_factor instead";
  if (!(std::isfinite(voxel_size) && voxel_size >= 0.0))
    return "voxel_size must be a positive number, or 0 to read it off the clouds";
  if (!positive(front_end.automatic_voxels_across))
    return "front_end.automatic_voxels_across must be positive";
  if (!(std::isfinite(inlier_threshold) && inlier_threshold >= 0.0))
    return "inlier_threshold must be a distance >= 0 (0: inlier_threshold_factor x voxel)";
  if (safeguard.correspondence_randomness < 1)
    return "safeguard.correspondence_randomness must be at least 1";
  if (safeguard.restarts < 1)
    return "safeguard.restarts must be at least 1";
  if (safeguard.second_opinion.alternatives < 0 || safeguard.second_opinion.hypotheses <= 0 ||
      !(safeguard.second_opinion.min_log_odds_gain >= 0.0) ||
      !std::isfinite(safeguard.second_opinion.min_log_odds_gain) ||
      !(safeguard.second_opinion.screen_log_odds >= 0.0) ||
      !(safeguard.second_opinion.min_confidence >= 0.0 && safeguard.second_opinion.min_confidence <= 1.0))
    return "safeguard.second_opinion needs alternatives >= 0, hypotheses > 0, a finite min_log_odds_gain >= 0, "
           "screen_log_odds >= 0 and min_confidence in [0, 1]";
  if (safeguard.disjoint_consensus.alternatives < 0 || safeguard.disjoint_consensus.icp_iterations < 0)
    return "safeguard.disjoint_consensus.alternatives and icp_iterations must be >= 0";
  if (safeguard.disjoint_consensus.alternatives > 0 && safeguard.correspondence_randomness > 1)
    return "safeguard.disjoint_consensus and safeguard.correspondence_randomness > 1 are two ways of ranking poses by "
           "landing: choose one";
  if (!(confidence.inlier_fraction >= 0.0 && confidence.inlier_fraction <= 1.0))
    return "confidence.inlier_fraction must lie in [0, 1]";
  if (confidence.min_support_inliers < 0 || confidence.min_support_voxels < 0)
    return "confidence.min_support_inliers and confidence.min_support_voxels must be >= 0";
  if (!(safeguard.ransac.edge_length_similarity >= 0.0 && safeguard.ransac.edge_length_similarity < 1.0))
    return "the edge-length similarity must lie in [0, 1)";
  if (!(std::isfinite(front_end.max_voxel_ratio) && front_end.max_voxel_ratio >= 1.0))
    return "front_end.max_voxel_ratio must be at least 1";
  if (!(weighting.network_min_voxels_across >= 0.0 &&
        weighting.network_max_voxels_across >= weighting.network_min_voxels_across))
    return "weighting.network_min_voxels_across must be >= 0 and at most weighting.network_max_voxels_across";
  if (!(std::isfinite(icp.fine_min_motion_factor) && icp.fine_min_motion_factor >= 0.0))
    return "icp.fine_min_motion_factor must be a number >= 0";
  if (front_end.coarse_min_points < 3)
    return "front_end.coarse_min_points must be at least 3";
  if (!positive(front_end.normal_radius_factor) || !positive(front_end.feature_radius_factor))
    return "normal and feature radius factors must be positive";
  if (front_end.exclude_dominant_plane && !positive(front_end.dominant_plane_distance_factor))
    return "front_end.dominant_plane_distance_factor must be a positive number";
  if (!(std::isfinite(front_end.match_approximate_eps) && front_end.match_approximate_eps >= 0.0))
    return "front_end.match_approximate_eps must be a number >= 0";
  if (!positive(inlier_threshold_factor) || !positive(refinement.quantization_factor) || !positive(icp.distance_factor))
    return "distance factors must be positive";
  if (safeguard.ransac.max_hypotheses <= 0 || safeguard.ransac.sample_size < 3 || safeguard.ransac.sample_size > 16 ||
      safeguard.guided.sample_size < 3 || safeguard.guided.sample_size > 16)
    return "RANSAC needs max_hypotheses > 0 and a sample size in [3, 16]";
  if (!(safeguard.ransac.confidence > 0.0 && safeguard.ransac.confidence <= 1.0) ||
      !(safeguard.guided.confidence > 0.0 && safeguard.guided.confidence <= 1.0))
    return "RANSAC confidence must be in (0, 1]";
  if (!(safeguard.guided.uniform_share >= 0.0 && safeguard.guided.uniform_share <= 1.0) ||
      !(safeguard.guided.weight_score >= 0.0) || safeguard.guided.min_hypotheses < 0)
    return "guided safeguard: uniform share in [0, 1], weight score >= 0, min hypotheses >= 0";
  if (safeguard.compatibility.candidates < 3 || safeguard.compatibility.seeds < 1 ||
      safeguard.compatibility.group_size < 2)
    return "compatibility consensus: at least 3 candidates, 1 seed and groups of 2";
  if (!(weighting.policy.weight_threshold >= 0.0 && weighting.policy.weight_threshold < 1.0))
    return "weight threshold must be in [0, 1)";
  if (weighting.policy.min_weight_sum < 0.0 || weighting.policy.min_weight_fraction < 0.0 ||
      weighting.policy.min_weight_fraction > 1.0)
    return "safeguard thresholds must be non-negative (fraction at most 1)";
  if (!(safeguard.verify_inlier_fraction >= 0.0 && safeguard.verify_inlier_fraction <= 1.0))
    return "safeguard.verify_inlier_fraction must lie in [0, 1]";
  if (!(confidence.min_voxels_across >= 0.0))
    return "confidence.min_voxels_across must be >= 0";
  if (!(confidence.min_confidence >= 0.0 && confidence.min_confidence <= 1.0))
    return "confidence.min_confidence must lie in [0, 1]";
  if (!(confidence.out_of_domain_min_confidence >= 0.0 && confidence.out_of_domain_min_confidence <= 1.0))
    return "confidence.out_of_domain_min_confidence must lie in [0, 1]";
  if (icp.max_iterations < 0 || refinement.consensus_hypotheses < 0)
    return "iteration counts must be positive";
  return {};
}

} // namespace pcl_dgr
