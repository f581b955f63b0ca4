#include "core_test_utils.h"
#include "test_support.h"

#include <pcl_dgr/core/correspondence_ransac.h>

#include <cstdlib>

using namespace pcl_dgr::core;

TEST_CASE("correspondence RANSAC finds the pose among 90% outliers", "[ransac]")
{
  CounterRng rng(41, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 2.0);
  const auto p = pcl_dgr_test::makeProblem(2000, truth, 0.01, 0.9, 3, 3.0);
  RansacOptions options;
  options.inlier_threshold = 0.05;
  options.max_hypotheses = 80000; // the reference budget
  options.sample_size = 4;
  const RansacResult r = correspondenceRansac(p.source, p.target, options);
  REQUIRE(r.ok);
  CHECK(r.hypotheses_generated == 80000);
  CHECK(rotationErrorDeg(r.transform.rotation, truth.rotation) < 2.0);
  CHECK(translationError(r.transform.translation, truth.translation) < 0.05);
  const int true_inliers = p.inlier.sum();
  CHECK(r.num_inliers >= 0.9 * true_inliers);
  CHECK(r.num_inliers <= true_inliers + 10); // outliers rarely fall within 5 cm by chance
}

TEST_CASE("correspondence RANSAC with pre-rejection and early stop does less work, same answer", "[ransac]")
{
  CounterRng rng(43, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 2.0);
  const auto p = pcl_dgr_test::makeProblem(3000, truth, 0.005, 0.7, 8, 3.0);
  RansacOptions options;
  options.inlier_threshold = 0.03;
  options.edge_length_similarity = 0.9;
  options.confidence = 0.999;
  options.refine_on_inliers = true;
  const RansacResult r = correspondenceRansac(p.source, p.target, options);
  REQUIRE(r.ok);
  CHECK(r.hypotheses_generated < options.max_hypotheses);
  CHECK(r.hypotheses_scored < r.hypotheses_generated);
  CHECK(rotationErrorDeg(r.transform.rotation, truth.rotation) < 0.5);
  CHECK(translationError(r.transform.translation, truth.translation) < 0.01);
}

TEST_CASE("correspondence RANSAC is deterministic per seed and independent of thread count", "[ransac][determinism]")
{
  CounterRng rng(47, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 2.0);
  const auto p = pcl_dgr_test::makeProblem(1500, truth, 0.01, 0.85, 12, 3.0);
  RansacOptions options;
  options.inlier_threshold = 0.05;
  options.max_hypotheses = 20000;
  options.seed = 1234;
  const auto run = [&] { return correspondenceRansac(p.source, p.target, options); };
  const RansacResult one = pcl_dgr_test::withThreads(1, run);
  const RansacResult two = pcl_dgr_test::withThreads(2, run);
  REQUIRE(one.ok);
  CHECK(one.transform.matrix() == two.transform.matrix());
  CHECK(one.inliers == two.inliers);
  options.seed = 99;
  const RansacResult other = correspondenceRansac(p.source, p.target, options);
  REQUIRE(other.ok);
  CHECK(other.transform.matrix() != one.transform.matrix()); // a different seed samples differently
}

TEST_CASE("correspondence RANSAC pre-tests hypotheses on large sets: same pose, less scoring, thread-free",
          "[ransac][determinism]")
{
  CounterRng rng(53, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 2.0);
  const auto p = pcl_dgr_test::makeProblem(60000, truth, 0.01, 0.8, 14, 3.0);
  RansacOptions options;
  options.inlier_threshold = 0.05;
  options.max_hypotheses = 6000;
  options.seed = 5;
  options.pretest_min_correspondences = 0; // every hypothesis scored in full
  const RansacResult full = correspondenceRansac(p.source, p.target, options);
  options.pretest_min_correspondences = 50000;
  const auto run = [&] { return correspondenceRansac(p.source, p.target, options); };
  const RansacResult one = pcl_dgr_test::withThreads(1, run);
  const RansacResult two = pcl_dgr_test::withThreads(2, run);
  REQUIRE(full.ok);
  REQUIRE(one.ok);
  CHECK(full.hypotheses_scored == full.hypotheses_generated);
  CHECK(one.hypotheses_scored < full.hypotheses_scored / 4);
  CHECK(one.transform.matrix() == two.transform.matrix());
  CHECK(one.hypotheses_scored == two.hypotheses_scored);
  CHECK(rotationErrorDeg(one.transform.rotation, truth.rotation) < 2.0);
  CHECK(translationError(one.transform.translation, truth.translation) < 0.05);
  CHECK(one.num_inliers >= 0.98 * full.num_inliers);
  INFO("scored " << one.hypotheses_scored << " of " << one.hypotheses_generated << " (full: " << full.hypotheses_scored
                 << ")");
}

TEST_CASE("correspondence RANSAC reports failure on unusable input", "[ransac][bad-input]")
{
  Eigen::Matrix3Xd a = Eigen::Matrix3Xd::Random(3, 2);
  CHECK_FALSE(correspondenceRansac(a, a).ok);
  Eigen::Matrix3Xd b = Eigen::Matrix3Xd::Random(3, 10), c = Eigen::Matrix3Xd::Random(3, 9);
  CHECK_FALSE(correspondenceRansac(b, c).ok);
  b(0, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(correspondenceRansac(b, b).ok);
}

namespace {

// Weights of an imperfect classifier: inliers mostly high, outliers mostly low, some of each wrong.
std::vector<float> noisyWeights(const pcl_dgr_test::Problem& p, double flip, std::uint64_t seed)
{
  CounterRng rng(seed, 3);
  std::vector<float> w(static_cast<std::size_t>(p.inlier.size()));
  for (Eigen::Index i = 0; i < p.inlier.size(); ++i) {
    const bool says_inlier = (p.inlier[i] != 0) != (rng.uniform() < flip);
    w[static_cast<std::size_t>(i)] = static_cast<float>(says_inlier ? 0.6 + 0.4 * rng.uniform() : 0.3 * rng.uniform());
  }
  return w;
}

} // namespace

TEST_CASE("guided RANSAC uses the weights: the same pose from far fewer hypotheses", "[ransac][guided]")
{
  CounterRng rng(53, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 2.0);
  const auto p = pcl_dgr_test::makeProblem(4000, truth, 0.01, 0.95, 21, 3.0); // 5 % inliers
  const std::vector<float> w = noisyWeights(p, 0.1, 7);
  RansacOptions uniform;
  uniform.inlier_threshold = 0.05;
  uniform.confidence = 0.999;
  RansacOptions guided = uniform;
  guided.sample_size = 3;
  guided.min_hypotheses = 1000;
  const RansacResult u = correspondenceRansac(p.source, p.target, uniform);
  const RansacResult g = correspondenceRansac(p.source, p.target, guided, &w);
  REQUIRE(u.ok);
  REQUIRE(g.ok);
  CHECK(rotationErrorDeg(g.transform.rotation, truth.rotation) < 2.0);
  CHECK(translationError(g.transform.translation, truth.translation) < 0.05);
  INFO("uniform " << u.hypotheses_generated << " hypotheses, guided " << g.hypotheses_generated);
  CHECK(g.hypotheses_generated * 10 <= u.hypotheses_generated);
  CHECK(g.score > g.num_inliers); // the gathered weight counts
}

TEST_CASE("guided RANSAC survives a confidently wrong weighting through its uniform share", "[ransac][guided]")
{
  CounterRng rng(59, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 2.0);
  const auto p = pcl_dgr_test::makeProblem(2000, truth, 0.01, 0.8, 23, 3.0);
  // Inverted weights: the network is sure of every outlier and gives every inlier zero.
  std::vector<float> w = noisyWeights(p, 1.0, 9);
  for (Eigen::Index i = 0; i < p.inlier.size(); ++i)
    if (p.inlier[i])
      w[static_cast<std::size_t>(i)] = 0.0f;
  RansacOptions o;
  o.sample_size = 3;
  o.inlier_threshold = 0.05;
  o.confidence = 0.999;
  o.min_hypotheses = 1000;
  o.weight_score = 0.0; // score by inliers alone, so that only the sampling is tested
  const RansacResult r = correspondenceRansac(p.source, p.target, o, &w);
  REQUIRE(r.ok);
  CHECK(rotationErrorDeg(r.transform.rotation, truth.rotation) < 2.0);
  o.uniform_share = 0.0; // without it no inlier is ever drawn
  const RansacResult locked = correspondenceRansac(p.source, p.target, o, &w);
  CHECK((!locked.ok || rotationErrorDeg(locked.transform.rotation, truth.rotation) > 2.0));
}

TEST_CASE("guided RANSAC is deterministic per seed and independent of thread count", "[ransac][guided][determinism]")
{
  CounterRng rng(61, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 2.0);
  const auto p = pcl_dgr_test::makeProblem(3000, truth, 0.01, 0.9, 25, 3.0);
  const std::vector<float> w = noisyWeights(p, 0.2, 11);
  RansacOptions o;
  o.inlier_threshold = 0.05;
  o.sample_size = 3;
  o.confidence = 0.999;
  o.min_hypotheses = 1000;
  o.seed = 77;
  std::vector<RansacResult> runs;
  for (int threads : {1, 2, 1})
    runs.push_back(pcl_dgr_test::withThreads(threads, [&] { return correspondenceRansac(p.source, p.target, o, &w); }));
  REQUIRE(runs[0].ok);
  for (const auto& r : runs) {
    CHECK(r.transform.matrix() == runs[0].transform.matrix());
    CHECK(r.inliers == runs[0].inliers);
    CHECK(r.hypotheses_generated == runs[0].hypotheses_generated);
    CHECK(r.score == runs[0].score);
  }
}

TEST_CASE("RANSAC scores bit-identically on the baseline and the AVX2 build of its scoring loop",
          "[ransac][guided][determinism]")
{
  // 3001 and 60003 correspondences: not whole lanes of eight, and the second large enough for the
  // pre-test. PCL_DGR_RANSAC_ISA=generic forces the baseline build; without AVX2 both runs use it.
  CounterRng rng(67, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 2.0);
  for (int n : {3001, 60003}) {
    const auto p = pcl_dgr_test::makeProblem(n, truth, 0.01, 0.85, 31, 3.0);
    const std::vector<float> w = noisyWeights(p, 0.2, 13);
    RansacOptions o;
    o.inlier_threshold = 0.05;
    o.max_hypotheses = 4000;
    o.seed = 3;
    for (const bool guided : {false, true}) {
      const auto run = [&] { return correspondenceRansac(p.source, p.target, o, guided ? &w : nullptr); };
      const RansacResult native = run();
      REQUIRE(setenv("PCL_DGR_RANSAC_ISA", "generic", 1) == 0);
      const RansacResult generic = run();
      unsetenv("PCL_DGR_RANSAC_ISA");
      INFO(n << " correspondences, guided " << guided);
      REQUIRE(native.ok);
      CHECK(native.transform.matrix() == generic.transform.matrix());
      CHECK(native.score == generic.score);
      CHECK(native.inliers == generic.inliers);
      CHECK(native.hypotheses_scored == generic.hypotheses_scored);
      CHECK(rotationErrorDeg(native.transform.rotation, truth.rotation) < 2.0);
    }
  }
}
