#pragma once
// DGRParameters by name, for the tools' name=value options: the one place that parses them.
#include "cli.h"

#include <pcl_dgr/registration/dgr_parameters.h>

#include <cmath>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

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

/// @brief Sets one DGRParameters field by its path in the struct (`icp.max_iterations`, `safeguard.ransac.max_hypotheses`; the tools' --set name=value); throws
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
  else if (name == "front_end.downsample") P.front_end.downsample = flag();
  else if (name == "front_end.descriptor") {
    if (v == "fpfh") P.front_end.descriptor = frontend::Descriptor::Fpfh;
    else if (v == "fcgf") P.front_end.descriptor = frontend::Descriptor::Fcgf;
    else throw std::invalid_argument("front_end.descriptor must be 'fpfh' or 'fcgf'");
  }
  else if (name == "front_end.normal_radius_factor") P.front_end.normal_radius_factor = num();
  else if (name == "front_end.feature_radius_factor") P.front_end.feature_radius_factor = num();
  else if (name == "front_end.normal_orientation") {
    if (v == "neighbourhood") P.front_end.normal_orientation = frontend::NormalOrientation::Neighbourhood;
    else if (v == "sensor_origin") P.front_end.normal_orientation = frontend::NormalOrientation::SensorOrigin;
    else throw std::invalid_argument("front_end.normal_orientation must be 'neighbourhood' or 'sensor_origin'");
  }
  else if (name == "front_end.use_input_normals") P.front_end.use_input_normals = flag();
  else if (name == "front_end.mutual_filter") P.front_end.mutual_filter = flag();
  else if (name == "front_end.match_search") {
    if (v == "auto") P.front_end.match_search = frontend::MatchSearch::Auto;
    else if (v == "brute_force") P.front_end.match_search = frontend::MatchSearch::BruteForce;
    else if (v == "kdtree") P.front_end.match_search = frontend::MatchSearch::KdTree;
    else if (v == "approximate_kdtree") P.front_end.match_search = frontend::MatchSearch::ApproximateKdTree;
    else throw std::invalid_argument("front_end.match_search must be 'auto', 'brute_force', 'kdtree' or 'approximate_kdtree'");
  }
  else if (name == "front_end.match_approximate_eps") P.front_end.match_approximate_eps = num();
  else if (name == "front_end.exclude_dominant_plane") P.front_end.exclude_dominant_plane = flag();
  else if (name == "front_end.dominant_plane_distance_factor") P.front_end.dominant_plane_distance_factor = num();
  else if (name == "front_end.max_voxel_ratio") P.front_end.max_voxel_ratio = num();
  else if (name == "weighting.network_min_voxels_across") P.weighting.network_min_voxels_across = num();
  else if (name == "weighting.network_max_voxels_across") P.weighting.network_max_voxels_across = num();
  else if (name == "front_end.coarse_to_fine") P.front_end.coarse_to_fine = flag();
  else if (name == "front_end.coarse_min_points") P.front_end.coarse_min_points = integer();
  else if (name == "weighting.policy.weight_threshold") P.weighting.policy.weight_threshold = num();
  else if (name == "weighting.policy.min_weight_sum") P.weighting.policy.min_weight_sum = num();
  else if (name == "weighting.policy.min_weight_fraction") P.weighting.policy.min_weight_fraction = num();
  else if (name == "safeguard.enabled") P.safeguard.enabled = flag();
  else if (name == "safeguard.verify_inlier_fraction") P.safeguard.verify_inlier_fraction = num();
  else if (name == "safeguard.method") {
    if (v == "guided_ransac" || v == "guided") P.safeguard.method = SafeguardMethod::GuidedRansac;
    else if (v == "correspondence_ransac" || v == "ransac") P.safeguard.method = SafeguardMethod::CorrespondenceRansac;
    else if (v == "prerejective") P.safeguard.method = SafeguardMethod::Prerejective;
    else throw std::invalid_argument("safeguard.method must be 'guided_ransac', 'correspondence_ransac' or 'prerejective'");
  }
  else if (name == "safeguard.min_inliers") P.safeguard.min_inliers = integer();
  else if (name == "front_end.automatic_voxels_across") P.front_end.automatic_voxels_across = num();
  else if (name == "inlier_threshold") P.inlier_threshold = num();
  else if (name == "safeguard.correspondence_randomness") P.safeguard.correspondence_randomness = integer();
  else if (name == "confidence.inlier_fraction") P.confidence.inlier_fraction = num();
  else if (name == "safeguard.restarts") P.safeguard.restarts = integer();
  else if (name == "confidence.min_support_inliers") P.confidence.min_support_inliers = integer();
  else if (name == "confidence.min_support_voxels") P.confidence.min_support_voxels = integer();
  else if (name == "inlier_threshold_factor") P.inlier_threshold_factor = num();
  else if (name == "safeguard.ransac.max_hypotheses") P.safeguard.ransac.max_hypotheses = integer();
  else if (name == "safeguard.ransac.sample_size") P.safeguard.ransac.sample_size = integer();
  else if (name == "safeguard.ransac.edge_length_similarity") P.safeguard.ransac.edge_length_similarity = num();
  else if (name == "safeguard.ransac.confidence") P.safeguard.ransac.confidence = num();
  else if (name == "safeguard.ransac.refine_on_inliers") P.safeguard.ransac.refine_on_inliers = flag();
  else if (name == "safeguard.guided.sample_size") P.safeguard.guided.sample_size = integer();
  else if (name == "safeguard.guided.confidence") P.safeguard.guided.confidence = num();
  else if (name == "safeguard.guided.uniform_share") P.safeguard.guided.uniform_share = num();
  else if (name == "safeguard.guided.weight_score") P.safeguard.guided.weight_score = num();
  else if (name == "safeguard.guided.min_hypotheses") P.safeguard.guided.min_hypotheses = integer();
  else if (name == "safeguard.compatibility.enabled") P.safeguard.compatibility.enabled = flag();
  else if (name == "safeguard.disjoint_consensus.alternatives") P.safeguard.disjoint_consensus.alternatives = integer();
  else if (name == "safeguard.disjoint_consensus.icp_iterations") P.safeguard.disjoint_consensus.icp_iterations = integer();
  else if (name == "safeguard.second_opinion.alternatives") P.safeguard.second_opinion.alternatives = integer();
  else if (name == "safeguard.second_opinion.hypotheses") P.safeguard.second_opinion.hypotheses = integer();
  else if (name == "safeguard.second_opinion.min_log_odds_gain") P.safeguard.second_opinion.min_log_odds_gain = num();
  else if (name == "safeguard.second_opinion.screen_log_odds") P.safeguard.second_opinion.screen_log_odds = num();
  else if (name == "safeguard.second_opinion.compatibility") P.safeguard.second_opinion.compatibility = flag();
  else if (name == "safeguard.second_opinion.min_confidence") P.safeguard.second_opinion.min_confidence = num();
  else if (name == "safeguard.compatibility.candidates") P.safeguard.compatibility.candidates = integer();
  else if (name == "safeguard.compatibility.seeds") P.safeguard.compatibility.seeds = integer();
  else if (name == "safeguard.compatibility.group_size") P.safeguard.compatibility.group_size = integer();
  else if (name == "safeguard.compatibility.tolerance_factor") P.safeguard.compatibility.tolerance_factor = num();
  else if (name == "refinement.enabled") P.refinement.enabled = flag();
  else if (name == "refinement.consensus_hypotheses") P.refinement.consensus_hypotheses = integer();
  else if (name == "refinement.quantization_factor") P.refinement.quantization_factor = num();
  else if (name == "refinement.options.solver") {
    if (v == "adam") P.refinement.options.solver = core::RefinementSolver::Adam;
    else if (v == "irls") P.refinement.options.solver = core::RefinementSolver::Irls;
    else throw std::invalid_argument("refinement.options.solver must be 'adam' or 'irls'");
  }
  else if (name == "icp.enabled") P.icp.enabled = flag();
  else if (name == "icp.distance_factor") P.icp.distance_factor = num();
  else if (name == "icp.max_iterations") P.icp.max_iterations = integer();
  else if (name == "icp.fine_min_motion_factor") P.icp.fine_min_motion_factor = num();
  else if (name == "confidence.min_confidence") P.confidence.min_confidence = num();
  else if (name == "confidence.min_voxels_across") P.confidence.min_voxels_across = num();
  else if (name == "confidence.out_of_domain_min_confidence") P.confidence.out_of_domain_min_confidence = num();
  else if (name == "confidence.out_of_domain_model") {
    // "network": the network model's calibration everywhere (the behaviour before the second one)
    if (v == "network") {
      P.confidence.out_of_domain_model = pcl_dgr::core::ConfidenceModel::defaultModel();
      P.confidence.out_of_domain_min_confidence = P.confidence.min_confidence;
    }
    else if (v == "out_of_domain") P.confidence.out_of_domain_model = pcl_dgr::core::ConfidenceModel::outOfDomainModel();
    else throw std::invalid_argument("confidence.out_of_domain_model must be 'network' or 'out_of_domain'");
  }
  else if (name == "seed") P.seed = static_cast<std::uint64_t>(integer());
  else if (name == "threads") P.threads = integer();
  else throw std::invalid_argument("unknown parameter '" + name + "'");
  // clang-format on
}

/// @brief The NAME=VALUE pairs of a --set list ("a=1,b=2"). @throws UsageError for an entry
/// without '='.
inline std::vector<std::pair<std::string, std::string>> parameterAssignments(const std::string& list)
{
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& kv : splitList(list, ',')) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos)
      throw UsageError("--set expects NAME=VALUE pairs, got '" + kv + "'");
    out.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
  }
  return out;
}

/// @brief Applies a --set list to @p P. @throws UsageError naming the bad entry.
inline void setParameters(pcl_dgr::DGRParameters& P, const std::string& list)
{
  for (const auto& [name, value] : parameterAssignments(list)) {
    try {
      setParameter(P, name, value);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--set: ") + e.what());
    }
  }
}

} // namespace pcl_dgr_cli
