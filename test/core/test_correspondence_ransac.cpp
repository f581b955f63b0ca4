#include "core_test_utils.h"
#include "test_support.h"

#include <pcl_dgr/core/correspondence_ransac.h>

#ifdef _OPENMP
#include <omp.h>
#endif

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
#ifdef _OPENMP
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
#endif
  const RansacResult one = correspondenceRansac(p.source, p.target, options);
#ifdef _OPENMP
  omp_set_num_threads(2);
#endif
  const RansacResult two = correspondenceRansac(p.source, p.target, options);
#ifdef _OPENMP
  omp_set_num_threads(saved);
#endif
  REQUIRE(one.ok);
  CHECK(one.transform.matrix() == two.transform.matrix());
  CHECK(one.inliers == two.inliers);
  options.seed = 99;
  const RansacResult other = correspondenceRansac(p.source, p.target, options);
  REQUIRE(other.ok);
  CHECK(other.transform.matrix() != one.transform.matrix()); // a different seed samples differently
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
