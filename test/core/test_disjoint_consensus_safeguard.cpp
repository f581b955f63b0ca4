#include "core/core_test_utils.h"

#include <pcl_dgr/core/disjoint_consensus_safeguard.h>

#include <catch2/catch.hpp>

using namespace pcl_dgr::core;

namespace {

// A scene whose matches hold two consistent groups: 150 right ones and 250 that agree on the scene
// turned end for end (a street's facades matched to the other side), among 600 random ones. The
// larger group's pose lands almost none of the source on the target.
struct TwoGroups {
  Eigen::Matrix3Xd cloud_source, cloud_target, source, target;
  RigidTransform truth, flipped;
};

TwoGroups makeTwoGroups(std::uint64_t seed)
{
  CounterRng rng(seed, 3);
  TwoGroups g;
  g.truth = pcl_dgr_test::randomTransform(rng, 3.0, 1.0);
  const pcl_dgr_test::Problem scene = pcl_dgr_test::makeProblem(2000, g.truth, 0.0, 0.0, seed);
  g.cloud_source = scene.source;
  g.cloud_target = scene.target;
  // The half turn about the box's vertical centre line, then the true motion.
  RigidTransform turn;
  turn.rotation = pcl_dgr_test::rotationAbout(Eigen::Vector3d::UnitZ(), M_PI);
  turn.translation = Eigen::Vector3d(2.0, 2.0, 0.0); // maps the box [0,2]^3 onto itself
  g.flipped.rotation = g.truth.rotation * turn.rotation;
  g.flipped.translation = g.truth.rotation * turn.translation + g.truth.translation;
  const int n = 1000;
  g.source.resize(3, n);
  g.target.resize(3, n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d x = g.cloud_source.col(i);
    g.source.col(i) = x;
    if (i < 150)
      g.target.col(i) = g.truth.apply(x);
    else if (i < 400)
      g.target.col(i) = g.flipped.apply(x);
    else
      g.target.col(i) = g.cloud_target.col(static_cast<Eigen::Index>(rng.uniformIndex(2000)));
  }
  return g;
}

DisjointConsensusOptions options(int alternatives, std::uint64_t seed = 1)
{
  DisjointConsensusOptions o;
  o.ransac.inlier_threshold = 0.02;
  o.ransac.sample_size = 3;
  o.ransac.max_hypotheses = 20000;
  o.ransac.confidence = 0.999;
  o.ransac.seed = seed;
  o.alternatives = alternatives;
  o.landing_threshold = 0.02;
  o.icp.max_correspondence_distance = 0.04;
  o.icp.max_iterations = 3;
  return o;
}

bool near(const RigidTransform& a, const RigidTransform& b, double tolerance = 1e-3)
{
  return (a.rotation - b.rotation).norm() < tolerance && (a.translation - b.translation).norm() < tolerance;
}

} // namespace

TEST_CASE("disjoint consensus ranks the groups of matches by the points they land, not by their size", "[core]")
{
  const TwoGroups g = makeTwoGroups(4);
  // The default safeguard takes the larger group: the problem is the one the safeguard is for.
  RansacOptions plain = options(0).ransac;
  const RansacResult ransac = correspondenceRansac(g.source, g.target, plain);
  REQUIRE(ransac.ok);
  CHECK(near(ransac.transform, g.flipped));

  const SafeguardOutcome one =
      disjointConsensusSafeguard(g.source, g.target, nullptr, g.cloud_source, g.cloud_target, options(0));
  REQUIRE(one.ok);
  // No alternatives: the largest group alone (ICP's three iterations move it a little: few of its
  // points have a target near them).
  CHECK(near(one.transform, g.flipped, 0.1));

  const SafeguardOutcome out =
      disjointConsensusSafeguard(g.source, g.target, nullptr, g.cloud_source, g.cloud_target, options(3));
  REQUIRE(out.ok);
  CHECK(out.method == "disjoint_consensus_ransac");
  CHECK(near(out.transform, g.truth));
  CHECK(out.num_inliers >= 150); // and the random matches that happen to fall within the threshold
  CHECK(out.num_inliers <= 160);
  CHECK(out.fitness == Approx(out.num_inliers / 1000.0));
  CHECK(out.hypotheses > one.hypotheses);
  CHECK(out.hypotheses <= 4 * one.hypotheses); // each further search draws at most the first's hypotheses
}

TEST_CASE("disjoint consensus is seeded, independent of the thread count, and fails cleanly", "[core]")
{
  const TwoGroups g = makeTwoGroups(8);
  const auto run = [&](int threads, std::uint64_t seed) {
    return pcl_dgr_test::withThreads(threads, [&] {
      return disjointConsensusSafeguard(g.source, g.target, nullptr, g.cloud_source, g.cloud_target, options(3, seed));
    });
  };
  const SafeguardOutcome a = run(1, 5), b = run(2, 5);
  CHECK(a.transform.matrix() == b.transform.matrix());
  CHECK(a.hypotheses == b.hypotheses);

  const Eigen::Matrix3Xd two = g.source.leftCols(2);
  const SafeguardOutcome none =
      disjointConsensusSafeguard(two, two, nullptr, g.cloud_source, g.cloud_target, options(3));
  CHECK_FALSE(none.ok);
  CHECK_FALSE(none.message.empty());
}

TEST_CASE("disjoint consensus can leave out the groups of poses found before and rank by a score", "[core]")
{
  const TwoGroups g = makeTwoGroups(4);
  // Given the flipped pose as found, the one further search finds the true group (the landing
  // ranks it; there is nothing else to rank).
  DisjointConsensusOptions o = options(1);
  o.found.push_back(g.flipped);
  const SafeguardOutcome after =
      disjointConsensusSafeguard(g.source, g.target, nullptr, g.cloud_source, g.cloud_target, o);
  REQUIRE(after.ok);
  CHECK(near(after.transform, g.truth));

  // A score replaces the landing: one that prefers the flipped pose makes it win among both groups.
  DisjointConsensusOptions scored = options(3);
  int calls = 0;
  scored.score = [&](const RigidTransform& pose) {
    ++calls;
    return -(pose.translation - g.flipped.translation).norm();
  };
  const SafeguardOutcome flipped =
      disjointConsensusSafeguard(g.source, g.target, nullptr, g.cloud_source, g.cloud_target, scored);
  REQUIRE(flipped.ok);
  CHECK(near(flipped.transform, g.flipped, 0.1));
  CHECK(calls >= 2);
}

TEST_CASE("disjoint consensus drops, unrefined, the poses that score below min_score_to_refine", "[core]")
{
  const TwoGroups g = makeTwoGroups(4);
  const auto isTruth = [&](const RigidTransform& pose) {
    return (pose.translation - g.truth.translation).norm() < 0.1;
  };
  int calls = 0;
  DisjointConsensusOptions o = options(3);
  o.score = [&](const RigidTransform& pose) {
    ++calls;
    return isTruth(pose) ? 1.0 : 0.2;
  };
  const SafeguardOutcome unscreened =
      disjointConsensusSafeguard(g.source, g.target, nullptr, g.cloud_source, g.cloud_target, o);
  const int searches = calls; // one score per search's refined pose
  REQUIRE(unscreened.ok);
  REQUIRE(searches >= 2);
  CHECK(isTruth(unscreened.transform));

  // Every pose is scored as RANSAC left it; only the true one reaches the bar and is refined and
  // scored again. The same poses and searches, so the same winner.
  calls = 0;
  o.min_score_to_refine = 0.5;
  const SafeguardOutcome screened =
      disjointConsensusSafeguard(g.source, g.target, nullptr, g.cloud_source, g.cloud_target, o);
  REQUIRE(screened.ok);
  CHECK(calls == searches + 1);
  CHECK(near(screened.transform, unscreened.transform, 1e-12));

  // Above the bar, poses are ranked by their score as before.
  o.score = [&](const RigidTransform& pose) { return isTruth(pose) ? 1.0 : 2.0; };
  CHECK_FALSE(
      isTruth(disjointConsensusSafeguard(g.source, g.target, nullptr, g.cloud_source, g.cloud_target, o).transform));

  // No pose worth refining: a clean failure, not a pose.
  o.score = [](const RigidTransform&) { return 0.0; };
  const SafeguardOutcome none =
      disjointConsensusSafeguard(g.source, g.target, nullptr, g.cloud_source, g.cloud_target, o);
  CHECK_FALSE(none.ok);
  CHECK(none.message.find("worth refining") != std::string::npos);
}
