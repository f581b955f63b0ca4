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
  o.threads = num_threads > 0 ? static_cast<unsigned>(num_threads) : 0u;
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

namespace {

double parseDouble(const std::string& name, const std::string& v)
{
  try {
    size_t used = 0;
    const double d = std::stod(v, &used);
    if (used == v.size())
      return d;
  } catch (const std::exception&) {
  }
  throw std::invalid_argument("parameter '" + name + "' expects a number, got '" + v + "'");
}

bool parseBool(const std::string& name, const std::string& v)
{
  if (v == "1" || v == "true" || v == "on" || v == "yes")
    return true;
  if (v == "0" || v == "false" || v == "off" || v == "no")
    return false;
  throw std::invalid_argument("parameter '" + name + "' expects true/false, got '" + v + "'");
}

} // namespace

void DGRParameters::set(const std::string& name, const std::string& v)
{
  auto num = [&]() { return parseDouble(name, v); };
  auto integer = [&]() {
    const double d = num();
    if (d != std::floor(d))
      throw std::invalid_argument("parameter '" + name + "' expects an integer, got '" + v + "'");
    return static_cast<int>(d);
  };
  auto flag = [&]() { return parseBool(name, v); };
  // One line per parameter reads as a table.
  // clang-format off
  if (name == "voxel_size") voxel_size = num();
  else if (name == "downsample") downsample = flag();
  else if (name == "normal_radius_factor") normal_radius_factor = num();
  else if (name == "feature_radius_factor") feature_radius_factor = num();
  else if (name == "normal_orientation") {
    if (v == "neighbourhood") normal_orientation = frontend::NormalOrientation::Neighbourhood;
    else if (v == "sensor_origin") normal_orientation = frontend::NormalOrientation::SensorOrigin;
    else throw std::invalid_argument("normal_orientation must be 'neighbourhood' or 'sensor_origin'");
  }
  else if (name == "use_input_normals") use_input_normals = flag();
  else if (name == "mutual_filter") mutual_filter = flag();
  else if (name == "match_search") {
    if (v == "auto") match_search = frontend::MatchSearch::Auto;
    else if (v == "brute_force") match_search = frontend::MatchSearch::BruteForce;
    else if (v == "kdtree") match_search = frontend::MatchSearch::KdTree;
    else if (v == "approximate_kdtree") match_search = frontend::MatchSearch::ApproximateKdTree;
    else throw std::invalid_argument("match_search must be 'auto', 'brute_force', 'kdtree' or 'approximate_kdtree'");
  }
  else if (name == "match_approximate_eps") match_approximate_eps = num();
  else if (name == "max_voxel_ratio") max_voxel_ratio = num();
  else if (name == "network_min_voxels_across") network_min_voxels_across = num();
  else if (name == "network_max_voxels_across") network_max_voxels_across = num();
  else if (name == "coarse_to_fine") coarse_to_fine = flag();
  else if (name == "coarse_min_points") coarse_min_points = integer();
  else if (name == "policy.weight_threshold") policy.weight_threshold = num();
  else if (name == "policy.min_weight_sum") policy.min_weight_sum = num();
  else if (name == "policy.min_weight_fraction") policy.min_weight_fraction = num();
  else if (name == "use_safeguard") use_safeguard = flag();
  else if (name == "verify_inlier_fraction") verify_inlier_fraction = num();
  else if (name == "safeguard_method") {
    if (v == "guided_ransac" || v == "guided") safeguard_method = SafeguardMethod::GuidedRansac;
    else if (v == "correspondence_ransac" || v == "ransac") safeguard_method = SafeguardMethod::CorrespondenceRansac;
    else if (v == "prerejective") safeguard_method = SafeguardMethod::Prerejective;
    else throw std::invalid_argument("safeguard_method must be 'guided_ransac', 'correspondence_ransac' or 'prerejective'");
  }
  else if (name == "min_safeguard_inliers") min_safeguard_inliers = integer();
  else if (name == "automatic_voxels_across") automatic_voxels_across = num();
  else if (name == "inlier_threshold") inlier_threshold = num();
  else if (name == "correspondence_randomness") correspondence_randomness = integer();
  else if (name == "inlier_fraction") inlier_fraction = num();
  else if (name == "safeguard_restarts") safeguard_restarts = integer();
  else if (name == "min_support_inliers") min_support_inliers = integer();
  else if (name == "min_support_voxels") min_support_voxels = integer();
  else if (name == "ransac_threshold_factor") ransac_threshold_factor = num();
  else if (name == "ransac_max_hypotheses") ransac_max_hypotheses = integer();
  else if (name == "ransac_sample_size") ransac_sample_size = integer();
  else if (name == "ransac_edge_length_similarity") ransac_edge_length_similarity = num();
  else if (name == "ransac_confidence") ransac_confidence = num();
  else if (name == "ransac_refine_on_inliers") ransac_refine_on_inliers = flag();
  else if (name == "guided_sample_size") guided_sample_size = integer();
  else if (name == "guided_confidence") guided_confidence = num();
  else if (name == "guided_uniform_share") guided_uniform_share = num();
  else if (name == "guided_weight_score") guided_weight_score = num();
  else if (name == "guided_min_hypotheses") guided_min_hypotheses = integer();
  else if (name == "compatibility_consensus") compatibility_consensus = flag();
  else if (name == "compatibility_candidates") compatibility_candidates = integer();
  else if (name == "compatibility_seeds") compatibility_seeds = integer();
  else if (name == "compatibility_group_size") compatibility_group_size = integer();
  else if (name == "compatibility_tolerance_factor") compatibility_tolerance_factor = num();
  else if (name == "use_refinement") use_refinement = flag();
  else if (name == "consensus_hypotheses") consensus_hypotheses = integer();
  else if (name == "refinement_quantization_factor") refinement_quantization_factor = num();
  else if (name == "refinement.solver") {
    if (v == "adam") refinement.solver = core::RefinementSolver::Adam;
    else if (v == "irls") refinement.solver = core::RefinementSolver::Irls;
    else throw std::invalid_argument("refinement.solver must be 'adam' or 'irls'");
  }
  else if (name == "use_icp") use_icp = flag();
  else if (name == "icp_distance_factor") icp_distance_factor = num();
  else if (name == "icp_max_iterations") icp_max_iterations = integer();
  else if (name == "fine_icp_min_motion_factor") fine_icp_min_motion_factor = num();
  else if (name == "min_confidence") min_confidence = num();
  else if (name == "seed") seed = static_cast<std::uint64_t>(integer());
  else if (name == "num_threads") num_threads = integer();
  else throw std::invalid_argument("unknown parameter '" + name + "'");
  // clang-format on
}

std::string DGRParameters::validate() const
{
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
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
  if (!(min_confidence >= 0.0 && min_confidence <= 1.0))
    return "min_confidence must lie in [0, 1]";
  if (icp_max_iterations < 0 || consensus_hypotheses < 0)
    return "iteration counts must be positive";
  return {};
}

} // namespace pcl_dgr
