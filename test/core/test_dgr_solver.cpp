#include "core_test_utils.h"
#include "test_support.h"

#include <pcl_dgr/core/correspondence_ransac.h>
#include <pcl_dgr/core/dgr_solver.h>

using namespace pcl_dgr::core;

namespace {

// Correspondences whose weight sits on two consistent groups: the true motion (60 % of the weight)
// and a wrong motion (40 %), as a network does on a scene with a symmetric part.
struct TwoGroups {
  Eigen::Matrix3Xd source, target;
  std::vector<float> weights;
  RigidTransform truth, wrong;
};

TwoGroups makeTwoGroups()
{
  CounterRng rng(61, 0);
  TwoGroups g;
  g.truth = pcl_dgr_test::randomTransform(rng, M_PI, 1.0);
  g.wrong = pcl_dgr_test::randomTransform(rng, M_PI, 1.0);
  const int n = 2000;
  g.source.resize(3, n);
  g.target.resize(3, n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d x(3 * rng.uniform(), 3 * rng.uniform(), 3 * rng.uniform());
    g.source.col(i) = x;
    float w = 0.0f;
    if (i < 600) {
      g.target.col(i) = g.truth.apply(x);
      w = 0.9f;
    } else if (i < 1000) {
      g.target.col(i) = g.wrong.apply(x);
      w = 0.9f;
    } else {
      g.target.col(i) = Eigen::Vector3d(3 * rng.uniform(), 3 * rng.uniform(), 3 * rng.uniform());
      w = 0.02f; // clipped away
    }
    g.weights.push_back(w);
  }
  return g;
}

} // namespace

TEST_CASE("weighted consensus finds the heaviest consistent group", "[solver]")
{
  const TwoGroups g = makeTwoGroups();
  Eigen::VectorXd w(static_cast<Eigen::Index>(g.weights.size()));
  for (std::size_t i = 0; i < g.weights.size(); ++i)
    w[static_cast<Eigen::Index>(i)] = g.weights[i] < 0.05f ? 0.0 : g.weights[i];
  const WeightedConsensusResult r = weightedConsensus(g.source, g.target, w, 0.05, 100, 3, 0);
  REQUIRE(r.ok);
  CHECK(rotationErrorDeg(r.transform.rotation, g.truth.rotation) < 0.5);
  CHECK(r.support == Approx(600 * 0.9).epsilon(0.01));
  CHECK(weightedSupport(g.source, g.target, w, g.wrong, 0.05) == Approx(400 * 0.9).epsilon(0.01));
}

TEST_CASE("DGR path starts the refinement from the heaviest consistent group", "[solver]")
{
  const TwoGroups g = makeTwoGroups();
  DgrSolverOptions o;
  o.policy.min_weight_sum = 100;
  o.refinement.quantization_size = 0.1;
  o.consensus_threshold = 0.1;
  for (const RefinementSolver solver : {RefinementSolver::Adam, RefinementSolver::Irls}) {
    o.refinement.solver = solver;
    const DgrSolution s = solveDgr(g.source, g.target, g.weights, o);
    INFO("solver " << toString(solver));
    REQUIRE(s.path == RegistrationPath::Dgr);
    CHECK(s.consensus_start); // Procrustes on both groups gathers less weight than the true group
    CHECK(rotationErrorDeg(s.transform.rotation, g.truth.rotation) < 0.5);
    // The reference's loss has a square-root tail, not a cut-off: the wrong group (40 % of the
    // weight) still pulls the optimum a few centimetres away.
    CHECK(translationError(s.transform.translation, g.truth.translation) < 0.05);
  }
}

TEST_CASE("safeguard decision follows the reference thresholds", "[solver]")
{
  CounterRng rng(67, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 1.0);
  const auto p = pcl_dgr_test::makeProblem(3000, truth, 0.005, 0.7, 9, 3.0);
  DgrSolverOptions o;
  o.ransac.inlier_threshold = 0.05;
  o.ransac.max_hypotheses = 20000;
  // Weights just under max(200, 0.05 N) = 200: safeguard; no weights at all: safeguard.
  std::vector<float> low(3000, 0.0f);
  for (int i = 0; i < 199; ++i)
    low[static_cast<std::size_t>(i)] = 1.0f;
  const DgrSolution a = solveDgr(p.source, p.target, low, o);
  CHECK(a.path == RegistrationPath::Safeguard);
  CHECK(a.weight_sum == Approx(199.0));
  const DgrSolution b = solveDgr(p.source, p.target, {}, o);
  CHECK(b.path == RegistrationPath::Safeguard);
  CHECK(b.converged);
  CHECK(rotationErrorDeg(b.transform.rotation, truth.rotation) < 2.0);
  // Weights below tau = 0.05 are clipped to zero and do not count.
  std::vector<float> faint(3000, 0.049f);
  const DgrSolution c = solveDgr(p.source, p.target, faint, o);
  CHECK(c.weight_sum == 0.0);
  CHECK(c.path == RegistrationPath::Safeguard);
  // Without the safeguard and without weights there is no pose, and it says so.
  o.use_safeguard = false;
  const DgrSolution d = solveDgr(p.source, p.target, {}, o);
  CHECK(d.path == RegistrationPath::None);
  CHECK_FALSE(d.converged);
  CHECK_FALSE(d.message.empty());
}

TEST_CASE("a weakly supported DGR pose is checked against the safeguard", "[solver]")
{
  // Confidently wrong weights, as a network gives them at low overlap: 85 % of the weight sits on
  // random correspondences, the 15 % true inliers get little. Weights alone pass the reference's
  // test, so only the verification can notice that the pose agrees with almost nothing.
  CounterRng rng(71, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 1.0);
  const int n = 3000;
  Eigen::Matrix3Xd source(3, n), target(3, n);
  std::vector<float> weights;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d x(3 * rng.uniform(), 3 * rng.uniform(), 3 * rng.uniform());
    source.col(i) = x;
    const bool inlier = i % 7 == 0; // ~14 %
    target.col(i) = inlier ? truth.apply(x) : Eigen::Vector3d(3 * rng.uniform(), 3 * rng.uniform(), 3 * rng.uniform());
    weights.push_back(inlier ? 0.06f : 0.9f);
  }
  DgrSolverOptions o;
  o.ransac.inlier_threshold = 0.05;
  o.ransac.max_hypotheses = 20000;
  o.consensus_threshold = 0.05;
  o.refinement.quantization_size = 0.05;

  o.verify_inlier_fraction = 0.0; // the reference: the weights decide, and they are wrong
  const DgrSolution reference = solveDgr(source, target, weights, o);
  CHECK(reference.path == RegistrationPath::Dgr);
  CHECK_FALSE(reference.verified);
  CHECK(rotationErrorDeg(reference.transform.rotation, truth.rotation) > 15.0);

  o.verify_inlier_fraction = 0.05;
  const DgrSolution verified = solveDgr(source, target, weights, o);
  INFO(verified.message);
  CHECK(verified.verified);
  CHECK(verified.path == RegistrationPath::Safeguard);
  CHECK(verified.converged);
  CHECK(rotationErrorDeg(verified.transform.rotation, truth.rotation) < 2.0);
  CHECK(verified.timings.get("safeguard") > 0.0);

  // A well supported DGR pose is not second-guessed: no safeguard run.
  std::vector<float> good(weights.size());
  for (int i = 0; i < n; ++i)
    good[static_cast<std::size_t>(i)] = i % 7 == 0 ? 0.9f : 0.0f;
  const DgrSolution fine = solveDgr(source, target, good, o);
  CHECK(fine.path == RegistrationPath::Dgr);
  CHECK_FALSE(fine.verified);
  CHECK(rotationErrorDeg(fine.transform.rotation, truth.rotation) < 1.0);
}
