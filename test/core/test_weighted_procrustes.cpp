#include "core_test_utils.h"
#include "test_support.h"

#include <pcl_dgr/core/weighted_procrustes.h>

#include <limits>

using namespace pcl_dgr::core;
using pcl_dgr_test::makeProblem;
using pcl_dgr_test::randomTransform;

TEST_CASE("weighted Procrustes recovers random rotations exactly, including near 180 degrees", "[procrustes]")
{
  CounterRng rng(7, 0);
  for (int trial = 0; trial < 50; ++trial) {
    RigidTransform truth = randomTransform(rng, M_PI, 5.0);
    if (trial % 5 == 0) // angles within 1e-6 rad of pi, where axis-angle formulas break down
      truth.rotation = pcl_dgr_test::rotationAbout(pcl_dgr_test::randomUnitVector(rng), M_PI - 1e-6 * rng.uniform());
    const auto p = makeProblem(50, truth, 0.0, 0.0, 100 + trial);
    const ProcrustesResult r = weightedProcrustes(p.source, p.target, Eigen::VectorXd::Ones(50));
    REQUIRE(r.ok());
    CHECK(rotationErrorDeg(r.transform.rotation, truth.rotation) < 1e-5);
    CHECK(translationError(r.transform.translation, truth.translation) < 1e-6);
    CHECK(r.transform.rotation.determinant() == Approx(1.0).margin(1e-12));
  }
}

TEST_CASE("weighted Procrustes ignores zero-weight outliers and tolerates noise", "[procrustes]")
{
  CounterRng rng(11, 0);
  const RigidTransform truth = randomTransform(rng, M_PI, 3.0);
  auto p = makeProblem(2000, truth, 0.005, 0.6, 5);
  for (int i = 0; i < 2000; ++i) // structured outliers: a consistent wrong offset
    if (!p.inlier[i])
      p.target.col(i) = truth.apply(p.source.col(i)) + Eigen::Vector3d(1.0, 0.0, 0.0);
  const Eigen::VectorXd w = p.inlier.cast<double>();
  const ProcrustesResult r = weightedProcrustes(p.source, p.target, w);
  REQUIRE(r.ok());
  CHECK(rotationErrorDeg(r.transform.rotation, truth.rotation) < 0.1);
  CHECK(translationError(r.transform.translation, truth.translation) < 0.005);
  // With the outliers weighted in, the estimate must be visibly worse: the test can fail.
  const ProcrustesResult all = weightedProcrustes(p.source, p.target, Eigen::VectorXd::Ones(2000));
  CHECK(translationError(all.transform.translation, truth.translation) > 0.3);
}

TEST_CASE("weighted Procrustes returns a proper rotation when the best orthogonal fit is a reflection", "[procrustes]")
{
  // Target = mirror image of the source: the unconstrained orthogonal Procrustes solution is a
  // reflection; the reflection fix must give det(R) = +1.
  CounterRng rng(3, 0);
  Eigen::Matrix3Xd src(3, 40), tgt(3, 40);
  for (int i = 0; i < 40; ++i) {
    src.col(i) << rng.uniform(), 2 * rng.uniform(), 3 * rng.uniform();
    tgt.col(i) << src(0, i), src(1, i), -src(2, i);
  }
  const ProcrustesResult r = weightedProcrustes(src, tgt, Eigen::VectorXd::Ones(40));
  REQUIRE(r.ok());
  CHECK(r.reflection[2] == -1.0);
  CHECK(r.transform.rotation.determinant() == Approx(1.0).margin(1e-12));
  CHECK((r.transform.rotation.transpose() * r.transform.rotation - Eigen::Matrix3d::Identity()).norm() < 1e-12);
}

TEST_CASE("weighted Procrustes uses the reference normalisation w/(sum w + eps)", "[procrustes]")
{
  const RigidTransform truth;
  auto p = makeProblem(10, truth, 0.0, 0.0, 9);
  const Eigen::VectorXd w = Eigen::VectorXd::Constant(10, 1e-7); // sum comparable to eps
  const ProcrustesResult r = weightedProcrustes(p.source, p.target, w);
  REQUIRE(r.ok());
  const double expected_scale = 1e-6 / (1e-6 + 1.1920929e-7);
  CHECK(r.source_mean.norm() == Approx(expected_scale * p.source.rowwise().mean().norm()).epsilon(1e-12));
}

TEST_CASE("weighted Procrustes flags degenerate and invalid input instead of returning garbage",
          "[procrustes][bad-input]")
{
  Eigen::Matrix3Xd src(3, 5), tgt(3, 5);
  for (int i = 0; i < 5; ++i) {
    src.col(i) << i, 2.0 * i, -1.0 * i; // collinear
    tgt.col(i) = src.col(i) + Eigen::Vector3d(1, 2, 3);
  }
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(5);
  CHECK(weightedProcrustes(src, tgt, ones).status == ProcrustesStatus::Degenerate);

  Eigen::Matrix3Xd good = Eigen::Matrix3Xd::Random(3, 5);
  CHECK(weightedProcrustes(good, good, Eigen::VectorXd::Zero(5)).status == ProcrustesStatus::TooFewPoints);
  Eigen::VectorXd two(5);
  two << 1, 1, 0, 0, 0;
  CHECK(weightedProcrustes(good, good, two).status == ProcrustesStatus::TooFewPoints);
  Eigen::VectorXd negative = ones;
  negative[2] = -0.5;
  CHECK(weightedProcrustes(good, good, negative).status == ProcrustesStatus::NegativeWeight);
  Eigen::Matrix3Xd nan = good;
  nan(1, 3) = std::numeric_limits<double>::quiet_NaN();
  CHECK(weightedProcrustes(nan, good, ones).status == ProcrustesStatus::NonFinite);
  CHECK(weightedProcrustes(good, good, Eigen::VectorXd::Ones(4)).status == ProcrustesStatus::SizeMismatch);
  Eigen::Matrix3Xd same(3, 5);
  same.colwise() = Eigen::Vector3d(1, 1, 1); // all points coincide
  CHECK(weightedProcrustes(same, same, ones).status == ProcrustesStatus::Degenerate);
  // Every failure leaves the identity, never a partial result.
  const ProcrustesResult r = weightedProcrustes(src, tgt, ones);
  CHECK(r.transform.matrix().isIdentity());
}

TEST_CASE("weighted Procrustes gradient in the weights matches finite differences", "[procrustes][gradient]")
{
  CounterRng rng(21, 0);
  const RigidTransform truth = randomTransform(rng, 2.5, 1.0);
  const auto p = makeProblem(12, truth, 0.05, 0.3, 4, 1.0);
  Eigen::VectorXd w(12);
  for (int i = 0; i < 12; ++i)
    w[i] = 0.1 + rng.uniform();
  w[3] = 0.0; // a clipped weight: gradient must still be defined
  const Eigen::Matrix3d g_R = Eigen::Matrix3d::Random();
  const Eigen::Vector3d g_t = Eigen::Vector3d::Random();
  auto loss = [&](const Eigen::VectorXd& ww) {
    const ProcrustesResult r = weightedProcrustes(p.source, p.target, ww);
    return (g_R.array() * r.transform.rotation.array()).sum() + g_t.dot(r.transform.translation);
  };
  const ProcrustesResult fwd = weightedProcrustes(p.source, p.target, w);
  REQUIRE(fwd.ok());
  const Eigen::VectorXd analytic = weightedProcrustesBackward(p.source, p.target, w, fwd, g_R, g_t);
  // Central differences in double with h = 1e-6: truncation error O(h^2) ~ 1e-12 and rounding
  // O(eps/h) ~ 1e-10, so 1e-6 relative leaves a wide margin while catching any wrong term.
  const double h = 1e-6;
  for (int i = 0; i < 12; ++i) {
    if (w[i] == 0.0)
      continue; // |w| is not differentiable at 0; checked separately below
    Eigen::VectorXd wp = w, wm = w;
    wp[i] += h;
    wm[i] -= h;
    const double numeric = (loss(wp) - loss(wm)) / (2 * h);
    CHECK(analytic[i] == Approx(numeric).epsilon(1e-6).margin(1e-8));
  }
  // One-sided difference at the clipped weight (only w >= 0 is valid input).
  Eigen::VectorXd wp = w;
  wp[3] += h;
  CHECK(analytic[3] == Approx((loss(wp) - loss(w)) / h).epsilon(1e-4).margin(1e-6));
}
