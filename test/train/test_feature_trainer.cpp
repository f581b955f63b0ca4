// FCGF training: the hardest-contrastive loss and its gradient, and a short run that learns.
#include "test_support.h"

#include <pcl_dgr/core/random.h>
#include <pcl_dgr/train/feature_trainer.h>

#include <Eigen/Geometry>

#include <cmath>

using namespace pcl_dgr::train;

namespace {

pcl_dgr::sparse::FeatureMatrix randomUnitRows(int n, int d, std::uint64_t seed)
{
  pcl_dgr::core::CounterRng rng(seed, 0);
  pcl_dgr::sparse::FeatureMatrix m(n, d);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < d; ++k)
      m(i, k) = static_cast<float>(rng.uniform() - 0.5);
    m.row(i).normalize();
  }
  return m;
}

} // namespace

TEST_CASE("hardest-contrastive loss: value and gradient by finite differences", "[train][fcgf]")
{
  const auto A = randomUnitRows(12, 8, 1), B = randomUnitRows(10, 8, 2);
  const std::vector<std::pair<int, int>> positives = {{0, 0}, {1, 3}, {4, 2}, {7, 9}, {11, 5}};
  const std::vector<int> src_cand = {0, 2, 3, 5, 6, 8, 11}, tgt_cand = {0, 1, 2, 4, 6, 7, 9};
  // Target row k may not be a negative of source row i when they are a positive pair.
  const auto excluded = [&](int i, int k) {
    for (const auto& p : positives)
      if (p.first == i && p.second == k)
        return true;
    return false;
  };
  const auto excluded_reverse = [&](int j, int k) { return excluded(k, j); };
  const auto loss = [&](const pcl_dgr::sparse::FeatureMatrix& a, const pcl_dgr::sparse::FeatureMatrix& b,
                        pcl_dgr::sparse::FeatureMatrix& ga, pcl_dgr::sparse::FeatureMatrix& gb) {
    return hardestContrastiveLoss(a, b, positives, src_cand, tgt_cand, excluded, excluded_reverse, 0.1, 1.4, ga, gb);
  };
  pcl_dgr::sparse::FeatureMatrix gA, gB;
  const ContrastiveLoss l = loss(A, B, gA, gB);
  REQUIRE(l.positive > 0.0);
  REQUIRE(l.negative > 0.0);
  CHECK(l.loss == Approx(l.positive + l.negative));

  // The positive term by hand: mean of relu(|a - b|^2 - 0.1).
  double positive = 0.0;
  for (const auto& [i, j] : positives)
    positive += std::max(0.0, static_cast<double>((A.row(i) - B.row(j)).squaredNorm()) - 0.1) / positives.size();
  CHECK(l.positive == Approx(positive).epsilon(1e-6));

  const float h = 1e-3f;
  int checked = 0;
  for (int side = 0; side < 2; ++side) {
    const auto& M = side == 0 ? A : B;
    const auto& G = side == 0 ? gA : gB;
    for (int r = 0; r < M.rows(); ++r)
      for (int c = 0; c < M.cols(); ++c) {
        auto Ap = A, Am = A, Bp = B, Bm = B;
        (side == 0 ? Ap : Bp)(r, c) += h;
        (side == 0 ? Am : Bm)(r, c) -= h;
        pcl_dgr::sparse::FeatureMatrix u, v;
        const double numeric = (loss(Ap, Bp, u, v).loss - loss(Am, Bm, u, v).loss) / (2.0 * h);
        CHECK(G(r, c) == Approx(numeric).epsilon(2e-2).margin(2e-3));
        ++checked;
      }
  }
  CHECK(checked == (12 + 10) * 8);
}

TEST_CASE("FCGF training: a short run on real scans separates matching voxels", "[train][fcgf][real]")
{
  // Real range scans of the bunny with their poses, at 5 mm voxels: the trainer must pull the
  // descriptors of matching voxels together (the inlier ratio of nearest-descriptor matches rises).
  const auto pairs =
      loadFeaturePairs(pcl_dgr::io::readPairList(pcl_dgr_test::dataFile("stanford_bunny/pairs.txt")), 0.00125);
  REQUIRE(pairs.size() >= 2);
  std::vector<FeaturePair> train_pairs(pairs.begin(), pairs.begin() + 2);
  FeatureTrainOptions o;
  o.voxel_size = 0.005;
  o.architecture = pcl_dgr::sparse::ResUNetConfig::compact(3, 1, 16, 3);
  o.architecture.normalize_output = true;
  o.epochs = 1;
  o.steps_per_epoch = 25;
  o.batch_size = 1;
  o.positives_per_pair = 512;
  o.batch_norm_recalibration = 4;
  o.seed = 3;
  o.random_rotation = false; // a few dozen steps learn the scans' frame, not yet rotation invariance
  FeatureTrainer trainer(o, train_pairs);
  trainer.initialise();
  const FeatureEvaluation before = trainer.evaluate(train_pairs, 0.01, 0.05, false);
  FeatureEpochReport r;
  for (int e = 0; e < 4; ++e)
    r = trainer.runEpoch({});
  const FeatureEvaluation after = trainer.evaluate(train_pairs, 0.01, 0.05, false);
  INFO("inlier ratio before " << before.mean_inlier_ratio << ", after " << after.mean_inlier_ratio);
  CHECK(r.loss < 1.5);
  CHECK(after.mean_inlier_ratio > 2.0 * before.mean_inlier_ratio);
  CHECK(after.mean_inlier_ratio > 0.02);
}

TEST_CASE("FCGF training: bad options are refused", "[train][fcgf]")
{
  std::vector<FeaturePair> one(1);
  one[0].source = {Eigen::Vector3f::Zero()};
  one[0].target = {Eigen::Vector3f::Zero()};
  CHECK_THROWS_AS(FeatureTrainer(FeatureTrainOptions{}, {}), std::invalid_argument);
  FeatureTrainOptions o;
  o.architecture = pcl_dgr::sparse::ResUNetConfig::small(); // 6D: not a descriptor network
  CHECK_THROWS_AS(FeatureTrainer(o, one), std::invalid_argument);
  o = FeatureTrainOptions{};
  o.voxel_size = 0.0;
  CHECK_THROWS_AS(FeatureTrainer(o, one), std::invalid_argument);
}
