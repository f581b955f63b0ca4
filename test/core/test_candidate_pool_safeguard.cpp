#include "core/core_test_utils.h"

#include <pcl_dgr/core/candidate_pool_safeguard.h>

#include <catch2/catch.hpp>

using namespace pcl_dgr::core;

namespace {

// A cloud and its moved copy; a pool of k candidates per source point in which the true match sits
// at a random rank among the others only for `true_share` of the points (a cluttered scene).
struct PoolProblem {
  Eigen::Matrix3Xd source, target, pool_source, pool_target;
  RigidTransform truth;
};

PoolProblem makePool(int n, int k, double true_share, std::uint64_t seed)
{
  CounterRng rng(seed, 7);
  PoolProblem p;
  p.truth = pcl_dgr_test::randomTransform(rng, 3.0, 1.0);
  const pcl_dgr_test::Problem base = pcl_dgr_test::makeProblem(n, p.truth, 0.001, 0.0, seed);
  p.source = base.source;
  p.target = base.target;
  p.pool_source.resize(3, n * k);
  p.pool_target.resize(3, n * k);
  for (int i = 0; i < n; ++i) {
    const bool has_truth = rng.uniform() < true_share;
    const int true_rank = static_cast<int>(rng.uniformIndex(static_cast<std::uint64_t>(k)));
    for (int r = 0; r < k; ++r) {
      const int col = i * k + r;
      p.pool_source.col(col) = p.source.col(i);
      const int j = has_truth && r == true_rank ? i : static_cast<int>(rng.uniformIndex(static_cast<std::uint64_t>(n)));
      p.pool_target.col(col) = p.target.col(j);
    }
  }
  return p;
}

CandidatePoolOptions poolOptions(std::uint64_t seed)
{
  CandidatePoolOptions o;
  o.ransac.inlier_threshold = 0.02;
  o.ransac.sample_size = 3;
  o.ransac.max_hypotheses = 40000;
  o.ransac.seed = seed;
  o.landing_threshold = 0.02;
  o.icp.max_correspondence_distance = 0.04;
  o.icp.max_iterations = 30;
  return o;
}

} // namespace

TEST_CASE("the candidate pool safeguard finds the pose when few candidates are right", "[core]")
{
  const PoolProblem p = makePool(400, 5, 0.25, 11); // 5 % of the pool is right
  const SafeguardOutcome out =
      candidatePoolSafeguard(p.pool_source, p.pool_target, nullptr, p.source, p.target, poolOptions(3));
  REQUIRE(out.ok);
  CHECK(out.method == "candidate_pool_ransac");
  CHECK(out.hypotheses <= 40000);
  CHECK((out.transform.rotation - p.truth.rotation).norm() < 1e-2);
  CHECK((out.transform.translation - p.truth.translation).norm() < 1e-2);
}

TEST_CASE("the candidate pool safeguard is seeded and independent of the thread count", "[core]")
{
  const PoolProblem p = makePool(300, 4, 0.3, 5);
  const auto run = [&](int threads, std::uint64_t seed) {
    return pcl_dgr_test::withThreads(threads, [&] {
      return candidatePoolSafeguard(p.pool_source, p.pool_target, nullptr, p.source, p.target, poolOptions(seed));
    });
  };
  const SafeguardOutcome one = run(1, 9), two = run(2, 9);
  CHECK(one.transform.matrix() == two.transform.matrix());
  CHECK(one.hypotheses == two.hypotheses);
}
