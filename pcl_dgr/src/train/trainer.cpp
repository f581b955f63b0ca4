#include <pcl_dgr/evaluation/pose_error.h>
#include <pcl_dgr/train/trainer.h>

#include <pcl_dgr/core/inlier_network.h>
#include <pcl_dgr/core/random.h>
#include <pcl_dgr/core/rigid_transform.h>
#include <pcl_dgr/core/weighted_procrustes.h>
#include <pcl_dgr/train/losses.h>

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <fstream>
#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace pcl_dgr {
namespace train {

namespace {

using core::uniformRotation;

// x' = s (R x + t) and y' = s y give p_tgt' = T' p_src' with R' = R_T R^T, t' = s (t_T - R' t).
void moveSource(Eigen::Matrix3Xd& src, Eigen::Matrix3Xd& tgt, Eigen::Matrix4d& gt, const Eigen::Matrix3d& R,
                const Eigen::Vector3d& t, double s)
{
  src = s * ((R * src).colwise() + t);
  tgt *= s;
  Eigen::Matrix4d out = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d Rn = gt.topLeftCorner<3, 3>() * R.transpose();
  out.topLeftCorner<3, 3>() = Rn;
  out.topRightCorner<3, 1>() = s * (gt.topRightCorner<3, 1>() - Rn * t);
  gt = out;
}

bool success(const Eigen::Matrix4d& T, const Eigen::Matrix4d& gt)
{
  return evaluation::SuccessRule::threeDMatch().accepts(evaluation::poseError(T, gt));
}

} // namespace

struct Trainer::Item {
  Eigen::Matrix3Xd source, target;
  std::vector<char> labels;
  Eigen::Matrix4d ground_truth;
};

Trainer::Trainer(TrainOptions options, std::vector<CorrespondenceSet> training)
    : options_(std::move(options)), training_(std::move(training))
{
  if (training_.empty())
    throw std::invalid_argument("no training pairs");
  if (options_.batch_size < 1 || options_.epochs < 1)
    throw std::invalid_argument("batch size and epochs must be positive");
  if (options_.optimizer != "sgd" && options_.optimizer != "adam")
    throw std::invalid_argument("optimizer must be 'sgd' or 'adam'");
  options_.architecture.validate();
  const double radius = options_.inlier_radius_factor * options_.voxel_size;
  for (const auto& s : training_)
    labels_.push_back(s.labels(radius));
}

void Trainer::makeOptimizer()
{
  if (options_.optimizer == "sgd")
    optimizer_ = std::make_unique<sparse::SGD>(network_->parameters(), options_.learning_rate, options_.momentum,
                                               options_.weight_decay);
  else
    optimizer_ = std::make_unique<sparse::Adam>(network_->parameters(), options_.learning_rate,
                                                std::make_pair(0.9, 0.999), 1e-8, options_.weight_decay);
}

void Trainer::initialise()
{
  network_ = std::make_shared<sparse::ResUNet>(options_.architecture);
  network_->initialize(options_.seed);
  network_->setBatchNormMomentum(options_.architecture.bn_momentum);
  makeOptimizer();
  completed_epochs_ = 0;
}

void Trainer::initialiseFrom(const std::string& model_path)
{
  sparse::LoadOptions lo;
  lo.use_mmap = false;
  lo.expected_architecture = options_.architecture;
  network_ = sparse::ModelFile::load(model_path, lo).network();
  network_->setBatchNormMomentum(options_.architecture.bn_momentum);
  makeOptimizer();
  completed_epochs_ = 0;
}

void Trainer::resume(const std::string& prefix)
{
  sparse::LoadOptions lo;
  lo.use_mmap = false;
  lo.expected_architecture = options_.architecture;
  sparse::ModelFile model = sparse::ModelFile::load(prefix + ".pdgr", lo);
  network_ = model.network();
  makeOptimizer();
  std::ifstream in(prefix + ".state", std::ios::binary);
  if (!in)
    throw std::runtime_error("cannot open checkpoint state '" + prefix + ".state'");
  std::int32_t epoch = 0;
  in.read(reinterpret_cast<char*>(&epoch), sizeof(epoch));
  if (!in || epoch < 0)
    throw std::runtime_error("checkpoint state '" + prefix + ".state' is corrupt");
  optimizer_->loadState(in);
  completed_epochs_ = epoch;
}

Trainer::Item Trainer::augment(const CorrespondenceSet& set, std::uint64_t stream) const
{
  core::CounterRng rng(options_.seed ^ 0xA5A5A5A5ull, stream);
  const std::size_t n = set.size();
  std::vector<std::size_t> pick(n);
  std::iota(pick.begin(), pick.end(), 0);
  std::size_t m = n;
  if (options_.max_correspondences > 0 && n > static_cast<std::size_t>(options_.max_correspondences)) {
    m = static_cast<std::size_t>(options_.max_correspondences);
    for (std::size_t i = 0; i < m; ++i)
      std::swap(pick[i], pick[i + rng.uniformIndex(n - i)]);
    std::sort(pick.begin(), pick.begin() + static_cast<long>(m)); // keep the front end's order
  }
  Item item;
  item.source.resize(3, static_cast<Eigen::Index>(m));
  item.target.resize(3, static_cast<Eigen::Index>(m));
  item.labels.resize(m);
  const std::vector<char>& labels = labels_[static_cast<std::size_t>(&set - training_.data())];
  for (std::size_t k = 0; k < m; ++k) {
    item.source.col(static_cast<Eigen::Index>(k)) = set.source.col(static_cast<Eigen::Index>(pick[k])).cast<double>();
    item.target.col(static_cast<Eigen::Index>(k)) = set.target.col(static_cast<Eigen::Index>(pick[k])).cast<double>();
    item.labels[k] = labels[pick[k]];
  }
  item.ground_truth = set.ground_truth;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  if (options_.random_rotation && m > 0) {
    // Centre the source, then rotate it over the whole sphere (reference: T = [R, -R mean]).
    R = uniformRotation(rng);
    t = -R * item.source.rowwise().mean();
  }
  double s = 1.0;
  if (rng.uniform() < options_.scale_probability)
    s = options_.scale_min + (options_.scale_max - options_.scale_min) * rng.uniform();
  moveSource(item.source, item.target, item.ground_truth, R, t, s);
  return item;
}

double Trainer::trainStep(const std::vector<const CorrespondenceSet*>& batch, std::uint64_t step_stream,
                          double* bce_sum, double* reg_sum, int* valid)
{
  network_->zeroGrad();
  double loss_sum = 0.0;
  const double per_item = 1.0 / static_cast<double>(batch.size());
  for (std::size_t b = 0; b < batch.size(); ++b) {
    const Item item = augment(*batch[b], step_stream * 64 + b);
    if (item.source.cols() < 3)
      continue;
    const core::CorrespondenceTensor in =
        core::buildCorrespondenceTensor(item.source, item.target, options_.voxel_size);
    const sparse::SparseTensor out = network_->forward(in.tensor, true);
    const sparse::FeatureMatrix& f = out.features();
    const std::size_t n = item.labels.size();
    std::vector<float> logits(n);
    for (std::size_t i = 0; i < n; ++i)
      logits[i] = f(in.row_of[i], 0);
    std::vector<double> g_bce, g_reg;
    const double bce = binaryCrossEntropy(logits, item.labels, options_.balanced_bce, g_bce);
    const ProcrustesLoss reg =
        procrustesLoss(item.source, item.target, logits, item.ground_truth, options_.weight_threshold,
                       options_.min_weight_sum, options_.translation_weight, g_reg);
    double loss = options_.bce_weight * bce + (reg.valid ? options_.procrustes_weight * reg.loss : 0.0);
    sparse::FeatureMatrix grad = sparse::FeatureMatrix::Zero(f.rows(), 1);
    for (std::size_t i = 0; i < n; ++i)
      grad(in.row_of[i], 0) += static_cast<float>(
          per_item * (options_.bce_weight * g_bce[i] + (reg.valid ? options_.procrustes_weight * g_reg[i] : 0.0)));
    if (!std::isfinite(loss) || !grad.allFinite()) {
      network_->releaseTape();
      continue; // the reference skips non-finite iterations
    }
    network_->backward(grad);
    network_->releaseTape();
    loss_sum += loss;
    *bce_sum += bce;
    if (reg.valid) {
      *reg_sum += reg.loss;
      ++*valid;
    }
  }
  if (sparse::gradientsFinite(network_->parameters()))
    optimizer_->step();
  return loss_sum;
}

EpochReport Trainer::runEpoch(const std::vector<CorrespondenceSet>& validation, const StepProgress& progress)
{
  if (!network_)
    throw std::logic_error("Trainer::runEpoch before initialise() or resume()");
  const auto t0 = std::chrono::steady_clock::now();
  EpochReport report;
  report.epoch = completed_epochs_ + 1;
  report.learning_rate = options_.learning_rate * std::pow(options_.learning_rate_decay, completed_epochs_);
  optimizer_->setLearningRate(report.learning_rate);

  // A fresh seeded order every epoch.
  core::CounterRng rng(options_.seed, static_cast<std::uint64_t>(report.epoch));
  const std::vector<std::size_t> order = core::shuffledIndices(training_.size(), rng);
  const std::size_t bs = static_cast<std::size_t>(options_.batch_size);
  const int steps =
      options_.steps_per_epoch > 0 ? options_.steps_per_epoch : static_cast<int>((training_.size() + bs - 1) / bs);
  double loss = 0.0, bce = 0.0, reg = 0.0;
  int valid = 0, items = 0;
  network_->setTraining(true);
  for (int s = 0; s < steps; ++s) {
    std::vector<const CorrespondenceSet*> batch;
    for (std::size_t b = 0; b < bs; ++b)
      batch.push_back(&training_[order[(static_cast<std::size_t>(s) * bs + b) % order.size()]]);
    const std::uint64_t stream = static_cast<std::uint64_t>(report.epoch) * 1000003ull + static_cast<std::uint64_t>(s);
    loss += trainStep(batch, stream, &bce, &reg, &valid);
    items += static_cast<int>(batch.size());
    if (progress)
      progress(s + 1, steps, loss / items);
  }
  network_->setTraining(false);
  if (options_.batch_norm_recalibration > 0)
    recalibrateBatchNorm(options_.batch_norm_recalibration);
  report.steps = steps;
  report.loss = items ? loss / items : 0.0;
  report.bce = items ? bce / items : 0.0;
  report.procrustes = valid ? reg / valid : 0.0;
  report.procrustes_valid_fraction = items ? static_cast<double>(valid) / items : 0.0;
  ++completed_epochs_;
  if (!validation.empty())
    report.validation = evaluate(validation);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

void Trainer::recalibrateBatchNorm(int count)
{
  // running = (1 - m) running + m batch with m = 1 / (k + 1) is the plain mean over k + 1 batches.
  for (int k = 0; k < count; ++k) {
    const CorrespondenceSet& set = training_[static_cast<std::size_t>(k) % training_.size()];
    const Item item = augment(set, 0xBA7C4000ull + static_cast<std::uint64_t>(k));
    if (item.source.cols() < 3)
      continue;
    network_->setBatchNormMomentum(static_cast<float>(1.0 / (k + 1)));
    const core::CorrespondenceTensor in =
        core::buildCorrespondenceTensor(item.source, item.target, options_.voxel_size);
    network_->forward(in.tensor, true);
    network_->releaseTape();
  }
  network_->setBatchNormMomentum(options_.architecture.bn_momentum);
}

Evaluation Trainer::evaluate(const std::vector<CorrespondenceSet>& pairs) const
{
  Evaluation e;
  ClassifierEvaluation classifier;
  int successes = 0, dgr_path = 0;
  double bce_sum = 0.0, inlier_sum = 0.0;
  const double radius = options_.inlier_radius_factor * options_.voxel_size;
  for (const auto& set : pairs) {
    if (set.size() < 3)
      continue;
    const Eigen::Matrix3Xd src = set.source.cast<double>(), tgt = set.target.cast<double>();
    const core::CorrespondenceTensor in = core::buildCorrespondenceTensor(src, tgt, options_.voxel_size);
    const sparse::SparseTensor out = network_->infer(in.tensor);
    std::vector<float> logits(set.size()), probs(set.size());
    for (std::size_t i = 0; i < set.size(); ++i) {
      logits[i] = out.features()(in.row_of[i], 0);
      probs[i] = core::sigmoid(logits[i]);
    }
    const std::vector<char> labels = set.labels(radius);
    std::vector<double> unused;
    bce_sum += binaryCrossEntropy(logits, labels, false, unused);
    classifier.add(probs, labels);
    Eigen::VectorXd w(static_cast<Eigen::Index>(set.size()));
    for (std::size_t i = 0; i < set.size(); ++i)
      w[static_cast<Eigen::Index>(i)] = probs[i] < options_.weight_threshold ? 0.0 : probs[i];
    const core::ProcrustesResult fit = core::weightedProcrustes(src, tgt, w);
    successes += fit.ok() && success(fit.transform.matrix(), set.ground_truth) ? 1 : 0;
    dgr_path += w.sum() >= std::max(200.0, 0.05 * static_cast<double>(set.size())) ? 1 : 0;
    inlier_sum += set.inlierRatio(radius);
    ++e.pairs;
  }
  if (e.pairs) {
    e.bce = bce_sum / e.pairs;
    e.procrustes_recall = static_cast<double>(successes) / e.pairs;
    e.dgr_path_fraction = static_cast<double>(dgr_path) / e.pairs;
    e.mean_inlier_ratio = inlier_sum / e.pairs;
  }
  e.classifier = classifier.evaluate(0.5);
  return e;
}

void Trainer::saveModel(const std::string& path, const std::vector<std::pair<std::string, std::string>>& metadata) const
{
  sparse::ModelMetadata m;
  m.architecture = network_->config();
  m.input_feature_type = "ones";
  m.voxel_size = options_.voxel_size;
  m.training = metadata;
  sparse::ModelFile::save(path, *network_, m);
}

void Trainer::saveCheckpoint(const std::string& prefix) const
{
  saveModel(prefix + ".pdgr", {{"checkpoint_epoch", std::to_string(completed_epochs_)}});
  std::ofstream out(prefix + ".state", std::ios::binary);
  if (!out)
    throw std::runtime_error("cannot write checkpoint state '" + prefix + ".state'");
  const std::int32_t epoch = completed_epochs_;
  out.write(reinterpret_cast<const char*>(&epoch), sizeof(epoch));
  optimizer_->saveState(out);
  if (!out)
    throw std::runtime_error("failed writing checkpoint state '" + prefix + ".state'");
}

std::vector<CorrespondenceSet> rotatedCopies(const std::vector<CorrespondenceSet>& pairs, int rotations,
                                             std::uint64_t seed, bool include_original)
{
  std::vector<CorrespondenceSet> out;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (include_original)
      out.push_back(pairs[i]);
    for (int k = 0; k < rotations; ++k) {
      core::CounterRng rng(seed, i * 1000003ull + static_cast<std::uint64_t>(k));
      const Eigen::Matrix3d R = uniformRotation(rng);
      const Eigen::Vector3d t(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
      Eigen::Matrix3Xd src = pairs[i].source.cast<double>(), tgt = pairs[i].target.cast<double>();
      CorrespondenceSet c = pairs[i];
      moveSource(src, tgt, c.ground_truth, R, t, 1.0);
      c.source = src.cast<float>();
      c.target = tgt.cast<float>();
      c.name += "_r" + std::to_string(k);
      out.push_back(std::move(c));
    }
  }
  return out;
}

} // namespace train
} // namespace pcl_dgr
