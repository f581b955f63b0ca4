#include "core_test_utils.h"
#include "test_support.h"

#include <pcl_dgr/core/compatibility_consensus.h>
#include <pcl_dgr/core/correspondence_ransac.h>
#include <pcl_dgr/omp_threads.h>

using namespace pcl_dgr::core;

// 2 % inliers among 3000: a uniform sample of three is all inliers once in 125 000 draws, so a
// RANSAC budget of a few thousand misses the pose, while the inliers' compatible group is plain.
TEST_CASE("compatibility consensus finds the pose among 98 % outliers where a small RANSAC budget does not",
          "[compatibility]")
{
  CounterRng rng(71, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 2.0);
  const auto p = pcl_dgr_test::makeProblem(3000, truth, 0.005, 0.98, 5, 3.0);
  const int true_inliers = p.inlier.sum();
  REQUIRE(true_inliers >= 40);

  CompatibilityConsensusOptions options;
  options.inlier_threshold = 0.03;
  options.max_candidates = 3000;
  const CompatibilityConsensusResult r = compatibilityConsensus(p.source, p.target, options);
  REQUIRE(r.ok);
  CHECK(r.candidates == 3000);
  CHECK(r.seeds > 0);
  CHECK(rotationErrorDeg(r.transform.rotation, truth.rotation) < 1.0);
  CHECK(translationError(r.transform.translation, truth.translation) < 0.02);
  CHECK(r.num_inliers >= 0.9 * true_inliers);
  CHECK(r.num_inliers <= true_inliers + 10);

  RansacOptions ro;
  ro.inlier_threshold = 0.03;
  ro.max_hypotheses = 2000;
  ro.sample_size = 3;
  const RansacResult rr = correspondenceRansac(p.source, p.target, ro);
  CHECK(rr.num_inliers < r.num_inliers / 2);
}

TEST_CASE("compatibility consensus gives the same pose on one thread and on several", "[compatibility]")
{
  CounterRng rng(73, 0);
  const RigidTransform truth = pcl_dgr_test::randomTransform(rng, M_PI, 2.0);
  const auto p = pcl_dgr_test::makeProblem(2500, truth, 0.01, 0.95, 9, 3.0);
  std::vector<float> weights(static_cast<std::size_t>(p.source.cols()));
  for (std::size_t k = 0; k < weights.size(); ++k)
    weights[k] = static_cast<float>(0.2 + 0.5 * p.inlier[static_cast<Eigen::Index>(k)] + 0.3 * rng.uniform());
  CompatibilityConsensusOptions options;
  options.inlier_threshold = 0.05;
  options.max_candidates = 800; // the heaviest 800 by weight
  CompatibilityConsensusResult one, many;
  {
    const pcl_dgr::ScopedOmpThreads threads(1);
    one = compatibilityConsensus(p.source, p.target, options, &weights);
  }
  {
    const pcl_dgr::ScopedOmpThreads threads(4);
    many = compatibilityConsensus(p.source, p.target, options, &weights);
  }
  REQUIRE(one.ok);
  CHECK(one.candidates == 800);
  CHECK(rotationErrorDeg(one.transform.rotation, truth.rotation) < 1.0);
  CHECK(one.transform.matrix() == many.transform.matrix());
  CHECK(one.score == many.score);
  CHECK(one.num_inliers == many.num_inliers);
}

TEST_CASE("compatibility consensus reports no pose on fewer than three correspondences or mismatched sets",
          "[compatibility]")
{
  const Eigen::Matrix3Xd two = Eigen::Matrix3Xd::Random(3, 2);
  CHECK_FALSE(compatibilityConsensus(two, two).ok);
  const Eigen::Matrix3Xd a = Eigen::Matrix3Xd::Random(3, 10), b = Eigen::Matrix3Xd::Random(3, 9);
  CHECK_FALSE(compatibilityConsensus(a, b).ok);
}

TEST_CASE("the truncated score ranks a tight group above a larger loose one", "[compatibility]")
{
  // 40 correspondences at 1 mm and 60 spread evenly below the 5 cm threshold: count 100 for the
  // loose pose, 40 for the tight one, yet the tight one scores higher.
  const double threshold = 0.05;
  Eigen::Matrix3Xd src = Eigen::Matrix3Xd::Zero(3, 100), tight = src, loose = src;
  for (int k = 0; k < 100; ++k) {
    src.col(k) = Eigen::Vector3d(0.1 * k, 0.0, 0.0);
    tight.col(k) = src.col(k) + Eigen::Vector3d(0.0, k < 40 ? 0.001 : 1.0, 0.0);
    loose.col(k) = src.col(k) + Eigen::Vector3d(0.0, threshold * (0.6 + 0.39 * (k % 7) / 6.0), 0.0);
  }
  int n_tight = 0, n_loose = 0;
  const double s_tight = truncatedScore(src, tight, RigidTransform{}, threshold, &n_tight);
  const double s_loose = truncatedScore(src, loose, RigidTransform{}, threshold, &n_loose);
  CHECK(n_tight == 40);
  CHECK(n_loose == 100);
  CHECK(s_tight > s_loose);
}
