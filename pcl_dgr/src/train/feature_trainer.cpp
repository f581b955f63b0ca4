#include <pcl_dgr/train/feature_trainer.h>

#include <pcl_dgr/core/radius_grid.h>
#include <pcl_dgr/core/random.h>
#include <pcl_dgr/frontend/fcgf_features.h>
#include <pcl_dgr/frontend/feature_matching.h>
#include <pcl_dgr/frontend/voxel_downsample.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/sparse/model_file.h>
#include <pcl_dgr/synth/dataset.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

namespace pcl_dgr {
namespace train {

namespace {

using core::uniformRotation;

std::vector<Eigen::Vector3f> voxelPoints(const std::vector<Eigen::Vector3f>& points, double voxel)
{
  const pcl::Indices kept = frontend::voxelDownsampleIndices(frontend::viewOf(points), voxel);
  std::vector<Eigen::Vector3f> out;
  out.reserve(kept.size());
  for (const auto i : kept)
    out.push_back(points[static_cast<std::size_t>(i)]);
  return out;
}

Eigen::Vector3d centroid(const std::vector<Eigen::Vector3f>& points)
{
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points)
    c += p.cast<double>();
  return points.empty() ? c : Eigen::Vector3d(c / static_cast<double>(points.size()));
}

std::vector<int> sampleRows(int n, int count, core::CounterRng& rng)
{
  std::vector<int> rows(static_cast<std::size_t>(n));
  std::iota(rows.begin(), rows.end(), 0);
  const int m = std::min(n, count);
  for (int i = 0; i < m; ++i)
    std::swap(rows[static_cast<std::size_t>(i)],
              rows[static_cast<std::size_t>(i) + rng.uniformIndex(static_cast<std::uint64_t>(n - i))]);
  rows.resize(static_cast<std::size_t>(m));
  return rows;
}

// One tensor for a whole batch: cloud c is shifted by c * 2^20 voxels along x, far beyond any
// kernel's reach, so the clouds do not see each other while batch norm sees all of them (as a
// MinkowskiEngine batch does through its batch index). first_row[c] is cloud c's first row.
template <typename ItemT>
std::vector<std::int32_t> batchCoordinates(const std::vector<ItemT>& items, double voxel,
                                           std::vector<std::int64_t>& first_row)
{
  constexpr std::int32_t kCloudOffset = 1 << 20;
  std::vector<std::int32_t> coords;
  first_row.clear();
  for (const ItemT& item : items)
    for (const auto* cloud : {&item.source, &item.target}) {
      first_row.push_back(static_cast<std::int64_t>(coords.size() / 3));
      const std::int32_t offset = kCloudOffset * static_cast<std::int32_t>(first_row.size() - 1);
      for (const auto& p : *cloud)
        for (int d = 0; d < 3; ++d) {
          const double c = std::floor(static_cast<double>(p[d]) / voxel);
          if (!(std::abs(c) < kCloudOffset / 2))
            throw std::invalid_argument("a training cloud spans more voxels than a batch can hold");
          coords.push_back(static_cast<std::int32_t>(c) + (d == 0 ? offset : 0));
        }
    }
  first_row.push_back(static_cast<std::int64_t>(coords.size() / 3));
  return coords;
}

} // namespace

std::vector<FeaturePair> loadFeaturePairs(const std::vector<io::RegistrationPair>& pairs, double thinning_voxel)
{
  std::unordered_map<std::string, std::vector<Eigen::Vector3f>> clouds;
  const auto cloudOf = [&](const std::string& path) -> const std::vector<Eigen::Vector3f>& {
    auto it = clouds.find(path);
    if (it != clouds.end())
      return it->second;
    const auto cloud = io::loadPointCloud<pcl::PointXYZ>(path);
    std::vector<Eigen::Vector3f> points;
    points.reserve(cloud->size());
    for (const auto& p : *cloud)
      if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
        points.emplace_back(p.x, p.y, p.z);
    if (thinning_voxel > 0.0)
      points = voxelPoints(points, thinning_voxel);
    return clouds.emplace(path, std::move(points)).first->second;
  };
  std::vector<FeaturePair> out;
  out.reserve(pairs.size());
  for (const auto& p : pairs) {
    FeaturePair f;
    f.name = p.name;
    f.source = cloudOf(p.source_path);
    f.target = cloudOf(p.target_path);
    f.ground_truth = p.ground_truth;
    out.push_back(std::move(f));
  }
  return out;
}

std::vector<FeaturePair> featurePairsFromSynthetic(const synth::Dataset& dataset, double min_overlap,
                                                   double thinning_voxel)
{
  std::vector<std::vector<Eigen::Vector3f>> thinned(dataset.fragments.size());
  std::vector<FeaturePair> out;
  for (const synth::FragmentPair& p : dataset.pairs) {
    if (p.overlap < min_overlap)
      continue;
    for (const int f : {p.source, p.target}) {
      auto& t = thinned[static_cast<std::size_t>(f)];
      if (t.empty())
        t = thinning_voxel > 0.0 ? voxelPoints(dataset.fragments[static_cast<std::size_t>(f)].points, thinning_voxel)
                                 : dataset.fragments[static_cast<std::size_t>(f)].points;
    }
    FeaturePair f;
    f.name = "synthetic_" + std::to_string(p.source) + "_" + std::to_string(p.target);
    f.source = thinned[static_cast<std::size_t>(p.source)];
    f.target = thinned[static_cast<std::size_t>(p.target)];
    f.ground_truth = p.transform;
    out.push_back(std::move(f));
  }
  return out;
}

sparse::ResUNetConfig defaultFcgfArchitecture()
{
  sparse::ResUNetConfig c = sparse::ResUNetConfig::exactResUNetBN2C(3, 1, 32, 5);
  c.name = "fcgf_half";
  // Measured on a 5k-voxel redkitchen fragment, 2 threads: ResUNetBN2C 30 ms per cloud, this 18 ms
  // (the budget is 20 ms); conv1 kernel 5 (125 taps) rather than the indoor reference's 7 (343).
  c.encoder_channels = {32, 64, 64, 128};
  c.decoder_channels = {32, 64, 64, 64};
  c.validate();
  return c;
}

ContrastiveLoss
hardestContrastiveLoss(const sparse::FeatureMatrix& source, const sparse::FeatureMatrix& target,
                       const std::vector<std::pair<int, int>>& positives, const std::vector<int>& source_candidates,
                       const std::vector<int>& target_candidates, const std::function<bool(int, int)>& excluded,
                       const std::function<bool(int, int)>& excluded_reverse, double positive_margin,
                       double negative_margin, sparse::FeatureMatrix& source_grad, sparse::FeatureMatrix& target_grad)
{
  ContrastiveLoss out;
  source_grad = sparse::FeatureMatrix::Zero(source.rows(), source.cols());
  target_grad = sparse::FeatureMatrix::Zero(target.rows(), target.cols());
  if (positives.empty())
    return out;
  const double P = static_cast<double>(positives.size());
  // Positives: relu(|a - b|^2 - m_p), as FCGF (squared distance, no square on the hinge).
  for (const auto& [i, j] : positives) {
    const Eigen::RowVectorXf d = source.row(i) - target.row(j);
    const double d2 = d.squaredNorm();
    if (d2 > positive_margin) {
      out.positive += (d2 - positive_margin) / P;
      source_grad.row(i) += static_cast<float>(2.0 / P) * d;
      target_grad.row(j) -= static_cast<float>(2.0 / P) * d;
    }
  }
  // Hardest negatives, each direction: relu(m_n - min_k |a - b_k|)^2 over the candidates.
  const auto direction = [&](bool forward, double weight) {
    const sparse::FeatureMatrix& A = forward ? source : target;
    const sparse::FeatureMatrix& B = forward ? target : source;
    sparse::FeatureMatrix& gA = forward ? source_grad : target_grad;
    sparse::FeatureMatrix& gB = forward ? target_grad : source_grad;
    const std::vector<int>& candidates = forward ? target_candidates : source_candidates;
    const auto& skip = forward ? excluded : excluded_reverse;
    std::vector<std::pair<int, int>> hardest; // (anchor row, negative row)
    std::vector<double> distance;
    for (const auto& pr : positives) {
      const int a = forward ? pr.first : pr.second;
      int best = -1;
      double best_d2 = std::numeric_limits<double>::infinity();
      for (const int k : candidates) {
        const double d2 = (A.row(a) - B.row(k)).squaredNorm();
        if (d2 < best_d2 && !skip(a, k)) {
          best_d2 = d2;
          best = k;
        }
      }
      if (best >= 0) {
        hardest.emplace_back(a, best);
        distance.push_back(std::sqrt(best_d2 + 1e-7));
      }
    }
    if (hardest.empty())
      return 0.0;
    const double n = static_cast<double>(hardest.size());
    double loss = 0.0;
    for (std::size_t h = 0; h < hardest.size(); ++h) {
      const double D = distance[h];
      if (D >= negative_margin)
        continue;
      loss += (negative_margin - D) * (negative_margin - D) / n;
      const auto [a, k] = hardest[h];
      const Eigen::RowVectorXf d = A.row(a) - B.row(k);
      const float g = static_cast<float>(weight * -2.0 * (negative_margin - D) / (n * D));
      gA.row(a) += g * d;
      gB.row(k) -= g * d;
    }
    return loss;
  };
  const double n0 = direction(true, 0.5), n1 = direction(false, 0.5);
  out.negative = 0.5 * (n0 + n1);
  out.loss = out.positive + out.negative;
  return out;
}

struct FeatureTrainer::Item {
  std::vector<Eigen::Vector3f> source, target; // voxel points, moved
  Eigen::Matrix4d ground_truth;                // p_tgt = T p_src, moved frames
  std::vector<std::pair<int, int>> positives;
};

FeatureTrainer::FeatureTrainer(FeatureTrainOptions options, std::vector<FeaturePair> training)
    : options_(std::move(options)), training_(std::move(training))
{
  if (training_.empty())
    throw std::invalid_argument("no training pairs");
  if (options_.batch_size < 1 || options_.epochs < 1 || options_.steps_per_epoch < 1)
    throw std::invalid_argument("batch size, epochs and steps per epoch must be positive");
  if (options_.optimizer != "sgd" && options_.optimizer != "adam")
    throw std::invalid_argument("optimizer must be 'sgd' or 'adam'");
  if (!(options_.voxel_size > 0.0) || options_.positives_per_pair < 1 || options_.negative_candidates < 1)
    throw std::invalid_argument("voxel size, positives and negative candidates must be positive");
  options_.architecture.validate();
  if (options_.architecture.dimension != 3 || !options_.architecture.normalize_output)
    throw std::invalid_argument("an FCGF network is 3D with normalised output");
}

FeatureTrainer::~FeatureTrainer() = default;

void FeatureTrainer::initialise()
{
  network_ = std::make_shared<sparse::ResUNet>(options_.architecture);
  network_->initialize(options_.seed);
  network_->setBatchNormMomentum(options_.architecture.bn_momentum);
  if (options_.optimizer == "sgd")
    optimizer_ = std::make_unique<sparse::SGD>(network_->parameters(), options_.learning_rate, options_.momentum,
                                               options_.weight_decay);
  else
    optimizer_ = std::make_unique<sparse::Adam>(network_->parameters(), options_.learning_rate,
                                                std::make_pair(0.9, 0.999), 1e-8, options_.weight_decay);
  completed_epochs_ = 0;
}

FeatureTrainer::Item FeatureTrainer::prepare(const FeaturePair& pair, std::uint64_t stream) const
{
  core::CounterRng rng(options_.seed ^ 0xFC6F0000ull, stream);
  const double v = options_.voxel_size;
  // Each cloud turned over the whole sphere about its centroid, both scaled alike, and shifted by
  // a random fraction of voxels (so the grid's phase varies): p' = s R (p - m) + t.
  Eigen::Matrix3d R0 = uniformRotation(rng), R1 = uniformRotation(rng);
  if (!options_.random_rotation)
    R0 = R1 = Eigen::Matrix3d::Identity();
  const double s = options_.scale_min + (options_.scale_max - options_.scale_min) * rng.uniform();
  const Eigen::Vector3d t0(v * 8 * rng.uniform(), v * 8 * rng.uniform(), v * 8 * rng.uniform());
  const Eigen::Vector3d t1(v * 8 * rng.uniform(), v * 8 * rng.uniform(), v * 8 * rng.uniform());
  const Eigen::Vector3d m0 = centroid(pair.source), m1 = centroid(pair.target);
  const auto move = [](const std::vector<Eigen::Vector3f>& in, const Eigen::Matrix3d& R, double scale,
                       const Eigen::Vector3d& m, const Eigen::Vector3d& t) {
    std::vector<Eigen::Vector3f> out(in.size());
    for (std::size_t i = 0; i < in.size(); ++i)
      out[i] = (scale * (R * (in[i].cast<double>() - m)) + t).cast<float>();
    return out;
  };
  Item item;
  item.source = voxelPoints(move(pair.source, R0, s, m0, t0), v);
  item.target = voxelPoints(move(pair.target, R1, s, m1, t1), v);
  const Eigen::Matrix3d RT = pair.ground_truth.topLeftCorner<3, 3>();
  const Eigen::Vector3d tT = pair.ground_truth.topRightCorner<3, 1>();
  item.ground_truth.setIdentity();
  item.ground_truth.topLeftCorner<3, 3>() = R1 * RT * R0.transpose();
  item.ground_truth.topRightCorner<3, 1>() =
      -item.ground_truth.topLeftCorner<3, 3>() * t0 + s * (R1 * (RT * m0 + tT - m1)) + t1;
  Eigen::Matrix3Xd target_points(3, static_cast<Eigen::Index>(item.target.size()));
  for (std::size_t j = 0; j < item.target.size(); ++j)
    target_points.col(static_cast<Eigen::Index>(j)) = item.target[j].cast<double>();
  const core::RadiusGrid target_grid(target_points, options_.positive_radius_factor * v);
  for (std::size_t i = 0; i < item.source.size(); ++i) {
    const Eigen::Vector3d q = item.ground_truth.topLeftCorner<3, 3>() * item.source[i].cast<double>() +
                              item.ground_truth.topRightCorner<3, 1>();
    const int j = target_grid.nearest(q);
    if (j >= 0)
      item.positives.emplace_back(static_cast<int>(i), j);
  }
  if (item.positives.size() > static_cast<std::size_t>(options_.positives_per_pair)) {
    const std::vector<int> keep = sampleRows(static_cast<int>(item.positives.size()), options_.positives_per_pair, rng);
    std::vector<std::pair<int, int>> sub;
    for (const int k : keep)
      sub.push_back(item.positives[static_cast<std::size_t>(k)]);
    item.positives = std::move(sub);
  }
  return item;
}

double FeatureTrainer::trainStep(const std::vector<const FeaturePair*>& batch, std::uint64_t stream, double* positive,
                                 double* negative)
{
  std::vector<Item> items;
  for (std::size_t b = 0; b < batch.size(); ++b)
    items.push_back(prepare(*batch[b], stream * 64 + b));
  const double v = options_.voxel_size;
  std::vector<std::int64_t> first_row;
  const std::vector<std::int32_t> coords = batchCoordinates(items, v, first_row);
  network_->zeroGrad();
  const sparse::SparseTensor out = network_->forward(sparse::SparseTensor::withOnes(3, coords), true);
  const sparse::FeatureMatrix& F = out.features();
  sparse::FeatureMatrix grad = sparse::FeatureMatrix::Zero(F.rows(), F.cols());
  double loss_sum = 0.0;
  core::CounterRng rng(options_.seed ^ 0x4E6A0000ull, stream);
  const double exclusion = options_.negative_exclusion_factor * v;
  for (std::size_t b = 0; b < items.size(); ++b) {
    const Item& item = items[b];
    const std::int64_t s0 = first_row[2 * b], s1 = first_row[2 * b + 1], s2 = first_row[2 * b + 2];
    const sparse::FeatureMatrix A = F.middleRows(s0, s1 - s0), B = F.middleRows(s1, s2 - s1);
    const Eigen::Matrix3d R = item.ground_truth.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = item.ground_truth.topRightCorner<3, 1>();
    const auto far = [&](int i, int k) {
      return (R * item.source[static_cast<std::size_t>(i)].cast<double>() + t -
              item.target[static_cast<std::size_t>(k)].cast<double>())
                 .norm() >= exclusion;
    };
    const std::vector<int> src_cand = sampleRows(static_cast<int>(A.rows()), options_.negative_candidates, rng);
    const std::vector<int> tgt_cand = sampleRows(static_cast<int>(B.rows()), options_.negative_candidates, rng);
    sparse::FeatureMatrix gA, gB;
    const ContrastiveLoss l = hardestContrastiveLoss(
        A, B, item.positives, src_cand, tgt_cand, [&](int i, int k) { return !far(i, k); },
        [&](int j, int k) { return !far(k, j); }, options_.positive_margin, options_.negative_margin, gA, gB);
    const float w = 1.0f / static_cast<float>(items.size());
    grad.middleRows(s0, s1 - s0) += w * gA;
    grad.middleRows(s1, s2 - s1) += w * gB;
    loss_sum += l.loss / static_cast<double>(items.size());
    *positive += l.positive / static_cast<double>(items.size());
    *negative += l.negative / static_cast<double>(items.size());
  }
  if (!std::isfinite(loss_sum) || !grad.allFinite()) {
    network_->releaseTape();
    return loss_sum;
  }
  network_->backward(grad);
  network_->releaseTape();
  if (sparse::gradientsFinite(network_->parameters()))
    optimizer_->step();
  return loss_sum;
}

void FeatureTrainer::recalibrateBatchNorm(int count)
{
  for (int k = 0; k < count; ++k) {
    const Item item = prepare(training_[static_cast<std::size_t>(k) % training_.size()],
                              0xBA7C5000ull + static_cast<std::uint64_t>(k));
    network_->setBatchNormMomentum(static_cast<float>(1.0 / (k + 1)));
    std::vector<std::int64_t> first_row;
    network_->forward(
        sparse::SparseTensor::withOnes(3, batchCoordinates(std::vector<Item>{item}, options_.voxel_size, first_row)),
        true);
    network_->releaseTape();
  }
  network_->setBatchNormMomentum(options_.architecture.bn_momentum);
}

FeatureEpochReport FeatureTrainer::runEpoch(const std::vector<FeaturePair>& validation,
                                            const FeatureStepProgress& progress)
{
  if (!network_)
    throw std::logic_error("FeatureTrainer::runEpoch before initialise()");
  const auto t0 = std::chrono::steady_clock::now();
  FeatureEpochReport report;
  report.epoch = completed_epochs_ + 1;
  report.learning_rate = options_.learning_rate * std::pow(options_.learning_rate_decay, completed_epochs_);
  optimizer_->setLearningRate(report.learning_rate);
  core::CounterRng rng(options_.seed, static_cast<std::uint64_t>(report.epoch));
  const std::vector<std::size_t> order = core::shuffledIndices(training_.size(), rng);
  const std::size_t bs = static_cast<std::size_t>(options_.batch_size);
  network_->setTraining(true);
  double loss = 0.0, pos = 0.0, neg = 0.0;
  for (int s = 0; s < options_.steps_per_epoch; ++s) {
    std::vector<const FeaturePair*> batch;
    for (std::size_t b = 0; b < bs; ++b)
      batch.push_back(&training_[order[(static_cast<std::size_t>(s) * bs + b) % order.size()]]);
    const std::uint64_t stream = static_cast<std::uint64_t>(report.epoch) * 1000003ull + static_cast<std::uint64_t>(s);
    loss += trainStep(batch, stream, &pos, &neg);
    if (progress)
      progress(s + 1, options_.steps_per_epoch, loss / (s + 1));
  }
  network_->setTraining(false);
  if (options_.batch_norm_recalibration > 0)
    recalibrateBatchNorm(options_.batch_norm_recalibration);
  report.steps = options_.steps_per_epoch;
  report.loss = loss / report.steps;
  report.positive = pos / report.steps;
  report.negative = neg / report.steps;
  ++completed_epochs_;
  if (!validation.empty())
    report.validation = evaluate(validation);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

FeatureEvaluation FeatureTrainer::evaluate(const std::vector<FeaturePair>& pairs, double inlier_distance,
                                           double min_inlier_ratio, bool move_source) const
{
  FeatureEvaluation e;
  double ratio_sum = 0.0, seconds = 0.0;
  int recalled = 0;
  const double v = options_.voxel_size;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const FeaturePair& pair = pairs[p];
    core::CounterRng rng(0xEFA1ull, p);
    const Eigen::Matrix3d R = move_source ? uniformRotation(rng) : Eigen::Matrix3d::Identity();
    std::vector<Eigen::Vector3f> source(pair.source.size());
    for (std::size_t i = 0; i < source.size(); ++i)
      source[i] = (R * pair.source[i].cast<double>()).cast<float>();
    source = voxelPoints(source, v);
    const std::vector<Eigen::Vector3f> target = voxelPoints(pair.target, v);
    if (source.size() < 3 || target.size() < 3)
      continue;
    const auto t = std::chrono::steady_clock::now();
    const auto describe = [&](const std::vector<Eigen::Vector3f>& pts) {
      const frontend::VoxelTensor in = frontend::buildVoxelTensor(pts, v);
      const sparse::FeatureMatrix f = network_->infer(in.tensor).features();
      sparse::FeatureMatrix out(static_cast<Eigen::Index>(pts.size()), f.cols());
      for (std::size_t i = 0; i < pts.size(); ++i)
        out.row(static_cast<Eigen::Index>(i)) = f.row(in.row_of[i]);
      return out;
    };
    const sparse::FeatureMatrix fs = describe(source), ft = describe(target);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count() / 2;
    const frontend::FeatureMatches m = frontend::matchFeatures(fs, ft);
    const Eigen::Matrix3d Rg = pair.ground_truth.topLeftCorner<3, 3>() * R.transpose();
    const Eigen::Vector3d tg = pair.ground_truth.topRightCorner<3, 1>();
    int inliers = 0;
    for (std::size_t k = 0; k < m.size(); ++k) {
      const Eigen::Vector3d q = Rg * source[static_cast<std::size_t>(m.source[k])].cast<double>() + tg;
      inliers += (q - target[static_cast<std::size_t>(m.target[k])].cast<double>()).norm() < inlier_distance ? 1 : 0;
    }
    const double ratio = m.size() ? static_cast<double>(inliers) / static_cast<double>(m.size()) : 0.0;
    ratio_sum += ratio;
    recalled += ratio > min_inlier_ratio ? 1 : 0;
    ++e.pairs;
  }
  if (e.pairs) {
    e.mean_inlier_ratio = ratio_sum / e.pairs;
    e.feature_match_recall = static_cast<double>(recalled) / e.pairs;
    e.seconds_per_cloud = seconds / e.pairs;
  }
  return e;
}

void FeatureTrainer::saveModel(const std::string& path,
                               const std::vector<std::pair<std::string, std::string>>& metadata) const
{
  sparse::ModelMetadata m;
  m.architecture = network_->config();
  m.input_feature_type = "ones";
  m.voxel_size = options_.voxel_size;
  m.training = metadata;
  sparse::ModelFile::save(path, *network_, m);
}

} // namespace train
} // namespace pcl_dgr
