#include <pcl_dgr/registration/dgr_parameters.h>

#include <cmath>
#include <stdexcept>

namespace pcl_dgr {

const char* toString(SafeguardMethod method)
{
  switch (method) {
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
  throw std::invalid_argument("unknown preset '" + name + "' (expected 'indoor' or 'outdoor')");
}

frontend::FrontEndOptions DGRParameters::frontEndOptions() const
{
  frontend::FrontEndOptions o;
  o.voxel_size = voxel_size;
  o.normal_radius_factor = normal_radius_factor;
  o.feature_radius_factor = feature_radius_factor;
  o.downsample = downsample;
  o.mutual = mutual_filter;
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
  o.refinement = refinement;
  o.refinement.quantization_size = refinement_quantization_factor * voxel_size;
  o.ransac.inlier_threshold = ransac_threshold_factor * voxel_size;
  o.ransac.max_hypotheses = ransac_max_hypotheses;
  o.ransac.sample_size = ransac_sample_size;
  o.ransac.edge_length_similarity = ransac_edge_length_similarity;
  o.ransac.confidence = ransac_confidence;
  o.ransac.refine_on_inliers = ransac_refine_on_inliers;
  o.ransac.seed = seed;
  return o;
}

std::string DGRParameters::validate() const
{
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(voxel_size))
    return "voxel_size must be a positive number";
  if (!positive(normal_radius_factor) || !positive(feature_radius_factor))
    return "normal and feature radius factors must be positive";
  if (!positive(ransac_threshold_factor) || !positive(refinement_quantization_factor) || !positive(icp_distance_factor) ||
      !positive(prerejective_distance_factor))
    return "distance factors must be positive";
  if (ransac_max_hypotheses <= 0 || ransac_sample_size < 3 || ransac_sample_size > 16)
    return "RANSAC needs max_hypotheses > 0 and a sample size in [3, 16]";
  if (!(ransac_confidence > 0.0 && ransac_confidence <= 1.0))
    return "RANSAC confidence must be in (0, 1]";
  if (!(policy.weight_threshold >= 0.0 && policy.weight_threshold < 1.0))
    return "weight threshold must be in [0, 1)";
  if (policy.min_weight_sum < 0.0 || policy.min_weight_fraction < 0.0 || policy.min_weight_fraction > 1.0)
    return "safeguard thresholds must be non-negative (fraction at most 1)";
  if (icp_max_iterations < 0 || prerejective_iterations <= 0)
    return "iteration counts must be positive";
  return {};
}

} // namespace pcl_dgr
