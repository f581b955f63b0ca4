// Losses of the inlier network: values and gradients (finite differences), the end-to-end path
// through weighted Procrustes, and the classifier metrics.
#include "test_support.h"

#include <pcl_dgr/core/random.h>
#include <pcl_dgr/core/rigid_transform.h>
#include <pcl_dgr/train/classifier_metrics.h>
#include <pcl_dgr/train/losses.h>

#include <Eigen/Geometry>

#include <cmath>

using namespace pcl_dgr::train;

TEST_CASE("BCE on logits: value and gradient, plain and balanced", "[train][loss]")
{
  const std::vector<float> logits = {2.0f, -1.0f, 0.5f, -3.0f, 0.0f};
  const std::vector<char> labels = {1, 0, 0, 0, 1};
  for (const bool balanced : {false, true}) {
    std::vector<double> g;
    const double loss = binaryCrossEntropy(logits, labels, balanced, g);
    // Reference value computed by hand: BCE = -[y log s + (1-y) log(1-s)].
    double expected = 0.0, pos = 0.0, neg = 0.0;
    for (std::size_t i = 0; i < logits.size(); ++i) {
      const double s = 1.0 / (1.0 + std::exp(-static_cast<double>(logits[i])));
      const double l = labels[i] ? -std::log(s) : -std::log(1.0 - s);
      expected += l / logits.size();
      (labels[i] ? pos : neg) += l;
    }
    if (balanced)
      expected = 0.5 * pos / 2.0 + 0.5 * neg / 3.0;
    CHECK(loss == Approx(expected).epsilon(1e-6));
    const double h = 1e-3; // float logits: central differences in double on the float grid
    for (std::size_t i = 0; i < logits.size(); ++i) {
      std::vector<float> lp = logits, lm = logits;
      lp[i] += static_cast<float>(h);
      lm[i] -= static_cast<float>(h);
      std::vector<double> unused;
      const double numeric =
          (binaryCrossEntropy(lp, labels, balanced, unused) - binaryCrossEntropy(lm, labels, balanced, unused)) /
          (2 * h);
      CHECK(g[i] == Approx(numeric).epsilon(1e-4).margin(1e-6));
    }
  }
}

TEST_CASE("rotation angle is the geodesic angle with a usable gradient down to zero", "[train][loss]")
{
  const Eigen::Matrix3d R0 = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  for (const double deg : {0.5, 1.0, 2.0, 10.0, 90.0, 170.0}) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d(0, 1, 1).normalized()) * R0;
    Eigen::Matrix3d g;
    const double a = rotationAngle(R, R0, &g);
    CHECK(a * 180.0 / M_PI == Approx(deg).epsilon(1e-9));
    // Below the reference's arccos(0.999) floor of 2.56 degrees the gradient is still non-zero.
    CHECK(g.norm() > 0.1);
    const double h = 1e-7;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        Eigen::Matrix3d Rp = R, Rm = R;
        Rp(r, c) += h;
        Rm(r, c) -= h;
        const double numeric = (rotationAngle(Rp, R0, nullptr) - rotationAngle(Rm, R0, nullptr)) / (2 * h);
        CHECK(g(r, c) == Approx(numeric).epsilon(1e-5).margin(1e-7));
      }
  }
}

TEST_CASE("Procrustes loss gradient in the logits matches finite differences", "[train][loss][gradient]")
{
  pcl_dgr::core::CounterRng rng(5, 0);
  const int n = 40;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, -1, 2).normalized()).toRotationMatrix();
  T.topRightCorner<3, 1>() << 0.3, -0.2, 0.5;
  Eigen::Matrix3Xd src(3, n), tgt(3, n);
  std::vector<float> logits(n);
  for (int i = 0; i < n; ++i) {
    src.col(i) << 2 * rng.uniform(), 2 * rng.uniform(), 2 * rng.uniform();
    const bool outlier = i % 3 == 0;
    const Eigen::Vector3d noise(0.02 * rng.uniform(), 0.02 * rng.uniform(), 0.02 * rng.uniform());
    tgt.col(i) = outlier ? Eigen::Vector3d(2 * rng.uniform(), 2 * rng.uniform(), 2 * rng.uniform())
                         : Eigen::Vector3d(T.topLeftCorner<3, 3>() * src.col(i) + T.topRightCorner<3, 1>() + noise);
    logits[static_cast<std::size_t>(i)] = static_cast<float>(4 * rng.uniform() - 1.5);
  }
  std::vector<double> grad;
  const ProcrustesLoss l = procrustesLoss(src, tgt, logits, T, 0.05, 1.0, 1.0, grad);
  REQUIRE(l.valid);
  CHECK(l.rotation_error > 0.0);
  const double h = 1e-3;
  int checked = 0;
  for (int i = 0; i < n; ++i) {
    const double p = 1.0 / (1.0 + std::exp(-static_cast<double>(logits[static_cast<std::size_t>(i)])));
    if (std::abs(p - 0.05) < 0.01)
      continue; // the clip at 0.05 is a step: no derivative right there
    std::vector<float> lp = logits, lm = logits;
    lp[static_cast<std::size_t>(i)] += static_cast<float>(h);
    lm[static_cast<std::size_t>(i)] -= static_cast<float>(h);
    std::vector<double> unused;
    const double numeric = (procrustesLoss(src, tgt, lp, T, 0.05, 1.0, 1.0, unused).loss -
                            procrustesLoss(src, tgt, lm, T, 0.05, 1.0, 1.0, unused).loss) /
                           (2 * h);
    // The loss is smooth in the logits away from the clip; h = 1e-3 on float logits bounds the
    // finite-difference error near 1e-6 relative.
    CHECK(grad[static_cast<std::size_t>(i)] == Approx(numeric).epsilon(2e-3).margin(1e-6));
    ++checked;
  }
  CHECK(checked > 30);
  // Too little weight: no loss, zero gradient (the reference skips such items).
  std::vector<float> low(n, -10.0f);
  const ProcrustesLoss none = procrustesLoss(src, tgt, low, T, 0.05, 10.0, 1.0, grad);
  CHECK_FALSE(none.valid);
  for (double g : grad)
    CHECK(g == 0.0);
}

TEST_CASE("classifier metrics: precision, recall and ROC AUC", "[train][metrics]")
{
  ClassifierEvaluation e;
  e.add({0.9f, 0.8f, 0.3f, 0.2f}, {1, 0, 1, 0});
  const ClassifierMetrics m = e.evaluate(0.5);
  CHECK(m.true_positives == 1);
  CHECK(m.false_positives == 1);
  CHECK(m.precision == Approx(0.5));
  CHECK(m.recall == Approx(0.5));
  CHECK(m.auc == Approx(0.75)); // 3 of the 4 positive-negative pairs are ordered correctly
  ClassifierEvaluation perfect;
  perfect.add({0.1f, 0.2f, 0.7f, 0.9f}, {0, 0, 1, 1});
  CHECK(perfect.evaluate(0.5).auc == Approx(1.0));
  ClassifierEvaluation ties;
  ties.add({0.5f, 0.5f}, {1, 0});
  CHECK(ties.evaluate(0.5).auc == Approx(0.5));
}
