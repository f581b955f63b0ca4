#pragma once
// DGRParameters by name, for the tools' name=value options: the one place that parses them.
#include <pcl_dgr/registration/dgr_parameters.h>

#include <cmath>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>

namespace pcl_dgr_cli {

namespace detail {

inline double parseDouble(const std::string& name, const std::string& v)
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

inline bool parseBool(const std::string& name, const std::string& v)
{
  if (v == "1" || v == "true" || v == "on" || v == "yes")
    return true;
  if (v == "0" || v == "false" || v == "off" || v == "no")
    return false;
  throw std::invalid_argument("parameter '" + name + "' expects true/false, got '" + v + "'");
}

} // namespace detail

/// @brief Sets one DGRParameters field by its name (the tools' --param name=value); throws
/// std::invalid_argument for an unknown name or a value that does not parse.
inline void setParameter(pcl_dgr::DGRParameters& P, const std::string& name, const std::string& v)
{
  using namespace pcl_dgr;
  auto num = [&]() { return detail::parseDouble(name, v); };
  auto integer = [&]() {
    const double d = num();
    if (d != std::floor(d))
      throw std::invalid_argument("parameter '" + name + "' expects an integer, got '" + v + "'");
    return static_cast<int>(d);
  };
  auto flag = [&]() { return detail::parseBool(name, v); };
  // One line per parameter reads as a table.
  // clang-format off
  if (name == "voxel_size") P.voxel_size = num();
  else if (name == "downsample") P.downsample = flag();
  else if (name == "normal_radius_factor") P.normal_radius_factor = num();
  else if (name == "feature_radius_factor") P.feature_radius_factor = num();
  else if (name == "normal_orientation") {
    if (v == "neighbourhood") P.normal_orientation = frontend::NormalOrientation::Neighbourhood;
    else if (v == "sensor_origin") P.normal_orientation = frontend::NormalOrientation::SensorOrigin;
    else throw std::invalid_argument("normal_orientation must be 'neighbourhood' or 'sensor_origin'");
  }
  else if (name == "use_input_normals") P.use_input_normals = flag();
  else if (name == "mutual_filter") P.mutual_filter = flag();
  else if (name == "match_search") {
    if (v == "auto") P.match_search = frontend::MatchSearch::Auto;
    else if (v == "brute_force") P.match_search = frontend::MatchSearch::BruteForce;
    else if (v == "kdtree") P.match_search = frontend::MatchSearch::KdTree;
    else if (v == "approximate_kdtree") P.match_search = frontend::MatchSearch::ApproximateKdTree;
    else throw std::invalid_argument("match_search must be 'auto', 'brute_force', 'kdtree' or 'approximate_kdtree'");
  }
  else if (name == "match_approximate_eps") P.match_approximate_eps = num();
  else if (name == "max_voxel_ratio") P.max_voxel_ratio = num();
  else if (name == "network_min_voxels_across") P.network_min_voxels_across = num();
  else if (name == "network_max_voxels_across") P.network_max_voxels_across = num();
  else if (name == "coarse_to_fine") P.coarse_to_fine = flag();
  else if (name == "coarse_min_points") P.coarse_min_points = integer();
  else if (name == "policy.weight_threshold") P.policy.weight_threshold = num();
  else if (name == "policy.min_weight_sum") P.policy.min_weight_sum = num();
  else if (name == "policy.min_weight_fraction") P.policy.min_weight_fraction = num();
  else if (name == "use_safeguard") P.use_safeguard = flag();
  else if (name == "verify_inlier_fraction") P.verify_inlier_fraction = num();
  else if (name == "safeguard_method") {
    if (v == "guided_ransac" || v == "guided") P.safeguard_method = SafeguardMethod::GuidedRansac;
    else if (v == "correspondence_ransac" || v == "ransac") P.safeguard_method = SafeguardMethod::CorrespondenceRansac;
    else if (v == "prerejective") P.safeguard_method = SafeguardMethod::Prerejective;
    else throw std::invalid_argument("safeguard_method must be 'guided_ransac', 'correspondence_ransac' or 'prerejective'");
  }
  else if (name == "min_safeguard_inliers") P.min_safeguard_inliers = integer();
  else if (name == "automatic_voxels_across") P.automatic_voxels_across = num();
  else if (name == "inlier_threshold") P.inlier_threshold = num();
  else if (name == "correspondence_randomness") P.correspondence_randomness = integer();
  else if (name == "inlier_fraction") P.inlier_fraction = num();
  else if (name == "safeguard_restarts") P.safeguard_restarts = integer();
  else if (name == "min_support_inliers") P.min_support_inliers = integer();
  else if (name == "min_support_voxels") P.min_support_voxels = integer();
  else if (name == "ransac_threshold_factor") P.ransac_threshold_factor = num();
  else if (name == "ransac_max_hypotheses") P.ransac_max_hypotheses = integer();
  else if (name == "ransac_sample_size") P.ransac_sample_size = integer();
  else if (name == "ransac_edge_length_similarity") P.ransac_edge_length_similarity = num();
  else if (name == "ransac_confidence") P.ransac_confidence = num();
  else if (name == "ransac_refine_on_inliers") P.ransac_refine_on_inliers = flag();
  else if (name == "guided_sample_size") P.guided_sample_size = integer();
  else if (name == "guided_confidence") P.guided_confidence = num();
  else if (name == "guided_uniform_share") P.guided_uniform_share = num();
  else if (name == "guided_weight_score") P.guided_weight_score = num();
  else if (name == "guided_min_hypotheses") P.guided_min_hypotheses = integer();
  else if (name == "compatibility_consensus") P.compatibility_consensus = flag();
  else if (name == "compatibility_candidates") P.compatibility_candidates = integer();
  else if (name == "compatibility_seeds") P.compatibility_seeds = integer();
  else if (name == "compatibility_group_size") P.compatibility_group_size = integer();
  else if (name == "compatibility_tolerance_factor") P.compatibility_tolerance_factor = num();
  else if (name == "use_refinement") P.use_refinement = flag();
  else if (name == "consensus_hypotheses") P.consensus_hypotheses = integer();
  else if (name == "refinement_quantization_factor") P.refinement_quantization_factor = num();
  else if (name == "refinement.solver") {
    if (v == "adam") P.refinement.solver = core::RefinementSolver::Adam;
    else if (v == "irls") P.refinement.solver = core::RefinementSolver::Irls;
    else throw std::invalid_argument("refinement.solver must be 'adam' or 'irls'");
  }
  else if (name == "use_icp") P.use_icp = flag();
  else if (name == "icp_distance_factor") P.icp_distance_factor = num();
  else if (name == "icp_max_iterations") P.icp_max_iterations = integer();
  else if (name == "fine_icp_min_motion_factor") P.fine_icp_min_motion_factor = num();
  else if (name == "min_confidence") P.min_confidence = num();
  else if (name == "confidence_min_voxels_across") P.confidence_min_voxels_across = num();
  else if (name == "out_of_domain_min_confidence") P.out_of_domain_min_confidence = num();
  else if (name == "out_of_domain_confidence_model") {
    // "network": the network model's calibration everywhere (the behaviour before the second one)
    if (v == "network") {
      P.out_of_domain_confidence_model = pcl_dgr::core::ConfidenceModel::defaultModel();
      P.out_of_domain_min_confidence = P.min_confidence;
    }
    else if (v == "out_of_domain") P.out_of_domain_confidence_model = pcl_dgr::core::ConfidenceModel::outOfDomainModel();
    else throw std::invalid_argument("out_of_domain_confidence_model must be 'network' or 'out_of_domain'");
  }
  else if (name == "seed") P.seed = static_cast<std::uint64_t>(integer());
  else if (name == "threads") P.threads = integer();
  else throw std::invalid_argument("unknown parameter '" + name + "'");
  // clang-format on
}

} // namespace pcl_dgr_cli
