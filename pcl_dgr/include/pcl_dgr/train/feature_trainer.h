#pragma once
/// @file Training of the FCGF descriptor network (FCGF, ICCV 2019): pairs of overlapping clouds,
/// whole-sphere rotations of each, the hardest-contrastive loss, feature-match recall.

#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/sparse/optimizer.h>
#include <pcl_dgr/sparse/resunet.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {
struct Dataset;
}
namespace train {

/// @brief Two overlapping clouds with p_tgt = ground_truth * p_src, as read (not voxelised).
struct FeaturePair {
  std::string name;
  std::vector<Eigen::Vector3f> source, target;
  Eigen::Matrix4d ground_truth = Eigen::Matrix4d::Identity();
};

/// @brief Reads the clouds of a pair list; each cloud is thinned to one point per
/// @p thinning_voxel (0: kept whole) so that every training step re-voxelises fewer points.
std::vector<FeaturePair> loadFeaturePairs(const std::vector<io::RegistrationPair>& pairs, double thinning_voxel);

/// @brief The pairs of a synthetic dataset (in memory) with at least @p min_overlap, thinned likewise.
std::vector<FeaturePair> featurePairsFromSynthetic(const synth::Dataset& dataset, double min_overlap,
                                                   double thinning_voxel);

/// @brief The network FCGF trains by default: the reference's ResUNetBN2C layout (D = 3, 32-d
/// normalised output) at half width on the three finer levels, conv1 kernel 5.
sparse::ResUNetConfig defaultFcgfArchitecture();

/// @brief Everything that defines an FCGF training run (with the data and the seed).
struct FeatureTrainOptions {
  sparse::ResUNetConfig architecture = defaultFcgfArchitecture();
  double voxel_size = 0.05;
  double positive_radius_factor = 1.5;  ///< voxel pairs this close (in voxels) under the truth are positives
  double negative_exclusion_factor = 3; ///< candidates this close to the positive's partner are not negatives
  double positive_margin = 0.1;         ///< on the squared descriptor distance of positives
  double negative_margin = 1.4;         ///< on the descriptor distance of hardest negatives
  int positives_per_pair = 1024;        ///< sampled positive pairs per cloud pair and step
  int negative_candidates = 256;        ///< random subset of each cloud searched for hardest negatives
  int epochs = 10;
  int steps_per_epoch = 100;
  int batch_size = 2; ///< cloud pairs per step, in one tensor (batch-norm statistics over the batch)
  std::string optimizer = "sgd";
  double learning_rate = 0.1;
  double learning_rate_decay = 0.99;
  double momentum = 0.8;
  double weight_decay = 1e-4;
  bool random_rotation = true;             ///< each cloud turned over the whole sphere every step
  double scale_min = 0.8, scale_max = 1.2; ///< random scale of both clouds
  int batch_norm_recalibration = 100;      ///< see TrainOptions::batch_norm_recalibration
  std::uint64_t seed = 0;
};

/// @brief Descriptor quality on a set of pairs (features after a seeded motion of the source).
struct FeatureEvaluation {
  int pairs = 0;
  double mean_inlier_ratio = 0.0;    ///< nearest-descriptor matches within tau1 under the truth
  double feature_match_recall = 0.0; ///< pairs whose inlier ratio exceeds tau2
  double seconds_per_cloud = 0.0;
};

/// @brief What an epoch did.
struct FeatureEpochReport {
  int epoch = 0;
  double learning_rate = 0.0;
  int steps = 0;
  double loss = 0.0, positive = 0.0, negative = 0.0; ///< means over the steps
  double seconds = 0.0;
  FeatureEvaluation validation;
};

using FeatureStepProgress = std::function<void(int step, int steps, double mean_loss)>;

/// @brief The hardest-contrastive loss of one cloud pair and its gradient in the descriptors.
/// `positives` are (source row, target row) pairs; `negatives_*` the candidate rows searched;
/// `excluded(i, k)` says target row k may not be a negative of source row i (and likewise for the
/// reverse direction with `excluded_reverse`).
struct ContrastiveLoss {
  double loss = 0.0, positive = 0.0, negative = 0.0;
};
ContrastiveLoss
hardestContrastiveLoss(const sparse::FeatureMatrix& source, const sparse::FeatureMatrix& target,
                       const std::vector<std::pair<int, int>>& positives, const std::vector<int>& source_candidates,
                       const std::vector<int>& target_candidates, const std::function<bool(int, int)>& excluded,
                       const std::function<bool(int, int)>& excluded_reverse, double positive_margin,
                       double negative_margin, sparse::FeatureMatrix& source_grad, sparse::FeatureMatrix& target_grad);

/// @brief Trains one FCGF network. Deterministic for a seed, the data and the thread count.
class FeatureTrainer {
public:
  FeatureTrainer(FeatureTrainOptions options, std::vector<FeaturePair> training);
  ~FeatureTrainer();

  void initialise();
  FeatureEpochReport runEpoch(const std::vector<FeaturePair>& validation, const FeatureStepProgress& progress = {});
  int completedEpochs() const { return completed_epochs_; }

  /// @brief FMR at tau1 = `inlier_distance` (m, scaled with the clouds) and tau2 = `min_inlier_ratio`,
  /// each source moved by a seeded rotation first.
  FeatureEvaluation evaluate(const std::vector<FeaturePair>& pairs, double inlier_distance = 0.1,
                             double min_inlier_ratio = 0.05, bool move_source = true) const;

  void saveModel(const std::string& path, const std::vector<std::pair<std::string, std::string>>& metadata) const;
  const sparse::ResUNet& network() const { return *network_; }

private:
  struct Item;
  Item prepare(const FeaturePair& pair, std::uint64_t stream) const;
  double trainStep(const std::vector<const FeaturePair*>& batch, std::uint64_t stream, double* positive,
                   double* negative);
  void recalibrateBatchNorm(int count);

  FeatureTrainOptions options_;
  std::vector<FeaturePair> training_;
  std::shared_ptr<sparse::ResUNet> network_;
  std::unique_ptr<sparse::Optimizer> optimizer_;
  int completed_epochs_ = 0;
};

} // namespace train
} // namespace pcl_dgr

PCL_DGR_API_END
