#include <pcl_dgr/registration/dgr_parameters.h>

#include <cmath>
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
  p.icp_max_iterations = 100;
  return p;
}

int DGRParameters::safeguardSampleSize() const
{
  switch (safeguard_method) {
  case SafeguardMethod::GuidedRansac: return guided_sample_size;
  case SafeguardMethod::CorrespondenceRansac: return ransac_sample_size;
  case SafeguardMethod::Prerejective: return ransac_sample_size;
  }
  return ransac_sample_size;
}

DGRParameters DGRParameters::outdoor()
{
  DGRParameters p;
  p.voxel_size = 0.30;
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
  o.normal_radius_factor = normal_radius_factor;
  o.feature_radius_factor = feature_radius_factor;
  o.downsample = downsample;
  o.orientation = normal_orientation;
  o.use_input_normals = use_input_normals;
  o.mutual = mutual_filter;
  o.match_search = match_search;
  o.match_approximate_eps = static_cast<float>(match_approximate_eps);
  o.threads = threads > 0 ? static_cast<unsigned>(threads) : 0u;
  return o;
}

core::DgrSolverOptions DGRParameters::solverOptions() const
{
  core::DgrSolverOptions o;
  o.policy = policy;
  o.use_safeguard = use_safeguard;
  o.min_safeguard_inliers = min_safeguard_inliers;
  o.use_refinement = use_refinement;
  o.consensus_hypotheses = consensus_hypotheses;
  o.verify_inlier_fraction = verify_inlier_fraction;
  o.consensus_threshold = ransac_threshold_factor * voxel_size;
  o.refinement = refinement;
  o.refinement.quantization_size = refinement_quantization_factor * voxel_size;
  o.ransac.inlier_threshold = inlierThreshold(voxel_size);
  o.ransac.max_hypotheses = ransac_max_hypotheses;
  o.ransac.sample_size = ransac_sample_size;
  o.ransac.edge_length_similarity = ransac_edge_length_similarity;
  o.ransac.confidence = ransac_confidence;
  o.ransac.refine_on_inliers = ransac_refine_on_inliers;
  o.ransac.seed = seed;
  o.guided_safeguard = safeguard_method == SafeguardMethod::GuidedRansac;
  if (o.guided_safeguard) {
    o.ransac.sample_size = guided_sample_size;
    o.ransac.confidence = guided_confidence;
    o.ransac.uniform_share = guided_uniform_share;
    o.ransac.weight_score = guided_weight_score;
    o.ransac.min_hypotheses = guided_min_hypotheses;
  }
  o.compatibility_consensus = compatibility_consensus;
  o.compatibility.inlier_threshold = o.ransac.inlier_threshold;
  o.compatibility.max_candidates = compatibility_candidates;
  o.compatibility.max_seeds = compatibility_seeds;
  o.compatibility.group_size = compatibility_group_size;
  o.compatibility.compatibility_tolerance = compatibility_tolerance_factor * voxel_size;
  return o;
}

std::string DGRParameters::validate() const
{
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (refinement.quantization_size != core::RefinementOptions{}.quantization_size)
    return "refinement.quantization_size follows the voxel: set refinement_quantization_factor instead";
  if (!(std::isfinite(voxel_size) && voxel_size >= 0.0))
    return "voxel_size must be a positive number, or 0 to read it off the clouds";
  if (!positive(automatic_voxels_across))
    return "automatic_voxels_across must be positive";
  if (!(std::isfinite(inlier_threshold) && inlier_threshold >= 0.0))
    return "inlier_threshold must be a distance >= 0 (0: ransac_threshold_factor x voxel)";
  if (correspondence_randomness < 1)
    return "correspondence_randomness must be at least 1";
  if (safeguard_restarts < 1)
    return "safeguard_restarts must be at least 1";
  if (!(inlier_fraction >= 0.0 && inlier_fraction <= 1.0))
    return "inlier_fraction must lie in [0, 1]";
  if (min_support_inliers < 0 || min_support_voxels < 0)
    return "min_support_inliers and min_support_voxels must be >= 0";
  if (!(ransac_edge_length_similarity >= 0.0 && ransac_edge_length_similarity < 1.0))
    return "the edge-length similarity must lie in [0, 1)";
  if (!(std::isfinite(max_voxel_ratio) && max_voxel_ratio >= 1.0))
    return "max_voxel_ratio must be at least 1";
  if (!(network_min_voxels_across >= 0.0 && network_max_voxels_across >= network_min_voxels_across))
    return "network_min_voxels_across must be >= 0 and at most network_max_voxels_across";
  if (!(std::isfinite(fine_icp_min_motion_factor) && fine_icp_min_motion_factor >= 0.0))
    return "fine_icp_min_motion_factor must be a number >= 0";
  if (coarse_min_points < 3)
    return "coarse_min_points must be at least 3";
  if (!positive(normal_radius_factor) || !positive(feature_radius_factor))
    return "normal and feature radius factors must be positive";
  if (!(std::isfinite(match_approximate_eps) && match_approximate_eps >= 0.0))
    return "match_approximate_eps must be a number >= 0";
  if (!positive(ransac_threshold_factor) || !positive(refinement_quantization_factor) || !positive(icp_distance_factor))
    return "distance factors must be positive";
  if (ransac_max_hypotheses <= 0 || ransac_sample_size < 3 || ransac_sample_size > 16 || guided_sample_size < 3 ||
      guided_sample_size > 16)
    return "RANSAC needs max_hypotheses > 0 and a sample size in [3, 16]";
  if (!(ransac_confidence > 0.0 && ransac_confidence <= 1.0) || !(guided_confidence > 0.0 && guided_confidence <= 1.0))
    return "RANSAC confidence must be in (0, 1]";
  if (!(guided_uniform_share >= 0.0 && guided_uniform_share <= 1.0) || !(guided_weight_score >= 0.0) ||
      guided_min_hypotheses < 0)
    return "guided safeguard: uniform share in [0, 1], weight score >= 0, min hypotheses >= 0";
  if (compatibility_candidates < 3 || compatibility_seeds < 1 || compatibility_group_size < 2)
    return "compatibility consensus: at least 3 candidates, 1 seed and groups of 2";
  if (!(policy.weight_threshold >= 0.0 && policy.weight_threshold < 1.0))
    return "weight threshold must be in [0, 1)";
  if (policy.min_weight_sum < 0.0 || policy.min_weight_fraction < 0.0 || policy.min_weight_fraction > 1.0)
    return "safeguard thresholds must be non-negative (fraction at most 1)";
  if (!(verify_inlier_fraction >= 0.0 && verify_inlier_fraction <= 1.0))
    return "verify_inlier_fraction must lie in [0, 1]";
  if (!(confidence_min_voxels_across >= 0.0))
    return "confidence_min_voxels_across must be >= 0";
  if (!(min_confidence >= 0.0 && min_confidence <= 1.0))
    return "min_confidence must lie in [0, 1]";
  if (!(out_of_domain_min_confidence >= 0.0 && out_of_domain_min_confidence <= 1.0))
    return "out_of_domain_min_confidence must lie in [0, 1]";
  if (icp_max_iterations < 0 || consensus_hypotheses < 0)
    return "iteration counts must be positive";
  return {};
}

} // namespace pcl_dgr
