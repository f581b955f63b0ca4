#include <pcl_dgr/core/dgr_solver.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace pcl_dgr {
namespace core {

const char* toString(RegistrationPath path)
{
  switch (path) {
  case RegistrationPath::None: return "none";
  case RegistrationPath::Dgr: return "dgr";
  case RegistrationPath::Safeguard: return "safeguard";
  case RegistrationPath::Guess: return "guess";
  }
  return "unknown";
}

SafeguardOutcome ransacSafeguard(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                 const RansacOptions& options, const std::vector<float>* weights)
{
  SafeguardOutcome out;
  out.method = weights ? "guided_ransac" : "correspondence_ransac";
  const RansacResult r = correspondenceRansac(source, target, options, weights);
  out.hypotheses = r.hypotheses_generated;
  out.ok = r.ok;
  out.transform = r.transform;
  out.num_inliers = r.num_inliers;
  out.fitness = r.fitness;
  if (!r.ok)
    out.message = "RANSAC found no hypothesis supported by enough correspondences";
  return out;
}

namespace {

// Correspondences within the RANSAC threshold under T, counted the same way for every pose.
int countInliers(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const RigidTransform& T,
                 double threshold)
{
  return static_cast<int>(
      std::lround(weightedSupport(source, target, Eigen::VectorXd::Ones(source.cols()), T, threshold)));
}

// The safeguard's pose against compatibility consensus, both compared refined on their inliers.
// Only the default safeguard is challenged: the candidate-pool and prerejective safeguards rank
// poses by the points that land, not by correspondences.
void challengeWithCompatibility(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                const DgrSolverOptions& options, const std::vector<float>* guide, DgrSolution& sol)
{
  if (!options.compatibility_consensus)
    return;
  ScopedStageTimer t(sol.timings, "compatibility");
  const CompatibilityConsensusOptions& co = options.compatibility;
  const CompatibilityConsensusResult cc = compatibilityConsensus(source, target, co, guide);
  if (!cc.ok)
    return;
  double incumbent = -1.0;
  if (sol.safeguard.ok)
    refineOnInliers(source, target, sol.safeguard.transform, co.inlier_threshold, co.refine_iterations, &incumbent);
  if (!(cc.score > incumbent))
    return;
  sol.safeguard.ok = true;
  sol.safeguard.transform = cc.transform;
  sol.safeguard.num_inliers = cc.num_inliers;
  sol.safeguard.fitness = static_cast<double>(cc.num_inliers) / static_cast<double>(source.cols());
  sol.safeguard.method += "+compatibility";
  sol.safeguard.message.clear();
}

void verifyAgainstSafeguard(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                            const DgrSolverOptions& options, const SafeguardFunction& safeguard, DgrSolution& sol)
{
  const double threshold = options.ransac.inlier_threshold;
  const std::vector<float>* guide = options.guided_safeguard && !sol.weights.empty() ? &sol.weights : nullptr;
  const int dgr_inliers = countInliers(source, target, sol.transform, threshold);
  const double needed = options.verify_inlier_fraction * static_cast<double>(source.cols());
  if (dgr_inliers >= needed)
    return;
  sol.verified = true;
  {
    ScopedStageTimer t(sol.timings, "safeguard");
    sol.safeguard = safeguard ? safeguard(source, target) : ransacSafeguard(source, target, options.ransac, guide);
  }
  if (!safeguard)
    challengeWithCompatibility(source, target, options, guide, sol);
  const int safeguard_inliers = sol.safeguard.ok ? countInliers(source, target, sol.safeguard.transform, threshold) : 0;
  std::ostringstream why;
  why << "; DGR pose supported by " << dgr_inliers << " correspondences (< " << needed << "), safeguard pose by "
      << safeguard_inliers;
  if (safeguard_inliers > dgr_inliers && safeguard_inliers >= options.min_safeguard_inliers) {
    sol.path = RegistrationPath::Safeguard;
    sol.transform = sol.safeguard.transform;
    why << ": safeguard pose taken";
  } else {
    why << ": DGR pose kept";
  }
  sol.message += why.str();
}

} // namespace

DgrSolution solveDgr(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const std::vector<float>& weights,
                     const DgrSolverOptions& options, const SafeguardFunction& safeguard)
{
  DgrSolution sol;
  const Eigen::Index n = source.cols();
  if (target.cols() != n) {
    sol.message = "source and target correspondence sets differ in size";
    return sol;
  }
  if (n < 3) {
    sol.message = "fewer than 3 correspondences";
    return sol;
  }
  sol.weights_available = !weights.empty();
  if (sol.weights_available && weights.size() != static_cast<size_t>(n)) {
    sol.message = "weighting stage returned " + std::to_string(weights.size()) + " weights for " + std::to_string(n) +
                  " correspondences";
    return sol;
  }

  // phi(w) = w if w >= tau else 0 (the reference zeroes w < 0.05).
  bool use_dgr = false;
  if (sol.weights_available) {
    sol.weights.resize(weights.size());
    for (size_t i = 0; i < weights.size(); ++i) {
      float w = weights[i];
      if (!std::isfinite(w)) {
        sol.message = "weighting stage returned a non-finite weight";
        return sol;
      }
      w = std::clamp(w, 0.0f, 1.0f);
      sol.weights[i] = w < options.policy.weight_threshold ? 0.0f : w;
      if (sol.weights[i] > 0.0f) {
        sol.weight_sum += sol.weights[i];
        ++sol.num_valid;
      }
    }
    const double needed = std::max(options.policy.min_weight_sum, options.policy.min_weight_fraction * n);
    use_dgr = !options.use_safeguard || sol.weight_sum >= needed;
    std::ostringstream why;
    why << "sum of clipped weights " << sol.weight_sum << (use_dgr ? " >= " : " < ") << needed;
    if (!options.use_safeguard)
      why << " (safeguard disabled)";
    sol.message = why.str();
  } else {
    sol.message = "no weights: safeguard";
  }

  if (use_dgr) {
    sol.path = RegistrationPath::Dgr;
    const Eigen::VectorXd w = Eigen::Map<const Eigen::VectorXf>(sol.weights.data(), n).cast<double>();
    ProcrustesResult pr;
    {
      ScopedStageTimer t(sol.timings, "procrustes");
      pr = weightedProcrustes(source, target, w);
    }
    sol.procrustes_status = pr.status;
    if (!pr.ok()) {
      sol.message += std::string("; weighted Procrustes failed: ") + toString(pr.status);
      if (!options.use_safeguard) {
        sol.path = RegistrationPath::None;
        return sol;
      }
    } else {
      sol.transform = pr.transform;
      sol.converged = true;
      if (options.consensus_hypotheses > 0) {
        ScopedStageTimer t(sol.timings, "consensus");
        const WeightedConsensusResult wc = weightedConsensus(source, target, w, options.consensus_threshold,
                                                             options.consensus_hypotheses, 3, options.ransac.seed);
        if (wc.ok && wc.support > weightedSupport(source, target, w, pr.transform, options.consensus_threshold)) {
          sol.transform = wc.transform;
          sol.consensus_start = true;
        }
      }
      if (options.use_refinement) {
        ScopedStageTimer t(sol.timings, "refinement");
        sol.refinement = refineRigidTransform(source, target, w, sol.transform, options.refinement);
        if (sol.refinement.ok)
          sol.transform = sol.refinement.transform;
      }
      if (options.use_safeguard && options.verify_inlier_fraction > 0.0)
        verifyAgainstSafeguard(source, target, options, safeguard, sol);
      return sol;
    }
  }

  // Safeguard.
  if (!options.use_safeguard) {
    sol.path = RegistrationPath::None;
    if (!sol.weights_available)
      sol.message = "no weights and the safeguard is disabled";
    return sol;
  }
  sol.path = RegistrationPath::Safeguard;
  const std::vector<float>* guide = options.guided_safeguard && !sol.weights.empty() ? &sol.weights : nullptr;
  {
    ScopedStageTimer t(sol.timings, "safeguard");
    sol.safeguard = safeguard ? safeguard(source, target) : ransacSafeguard(source, target, options.ransac, guide);
  }
  if (!safeguard)
    challengeWithCompatibility(source, target, options, guide, sol);
  sol.converged = sol.safeguard.ok && sol.safeguard.num_inliers >= options.min_safeguard_inliers;
  if (sol.converged) {
    sol.transform = sol.safeguard.transform;
  } else {
    sol.path = RegistrationPath::None;
    sol.transform = RigidTransform{};
    sol.message += "; safeguard failed (" + std::to_string(sol.safeguard.num_inliers) + " inliers)" +
                   (sol.safeguard.message.empty() ? "" : ": " + sol.safeguard.message);
  }
  return sol;
}

} // namespace core
} // namespace pcl_dgr
