#pragma once
/// @file Training of the 6D inlier network (reference section 3): augmentation, the BCE and
/// Procrustes losses back-propagated into the network, SGD or Adam, validation, checkpoints.

#include <pcl_dgr/sparse/model_file.h>
#include <pcl_dgr/sparse/optimizer.h>
#include <pcl_dgr/sparse/resunet.h>
#include <pcl_dgr/train/classifier_metrics.h>
#include <pcl_dgr/train/correspondence_dataset.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace train {

/// @brief Everything that defines a training run (with the data and the seed).
struct TrainOptions {
  sparse::ResUNetConfig architecture = sparse::ResUNetConfig::compact();
  double voxel_size = 0.05;
  double inlier_radius_factor = 4.0; ///< label radius = factor x voxel (reference: 4)
  int epochs = 10;
  int steps_per_epoch = 0;       ///< optimiser steps per epoch; 0 = one pass over the data
  int batch_size = 4;            ///< pairs per optimiser step (gradients averaged)
  std::string optimizer = "sgd"; ///< "sgd" (reference: momentum 0.8, wd 1e-4) or "adam"
  double learning_rate = 0.1;
  double learning_rate_decay = 0.99; ///< per epoch (reference: ExponentialLR(0.99) per epoch)
  double momentum = 0.8;
  double weight_decay = 1e-4;
  double bce_weight = 1.0;
  double procrustes_weight = 1.0;
  bool balanced_bce = false; ///< reference default: unbalanced
  double translation_weight = 1.0;
  double weight_threshold = 0.05; ///< as at inference
  double min_weight_sum = 10.0;   ///< items with sum w <= this get no Procrustes loss (reference)
  bool random_rotation = true;    ///< whole-sphere rotations of the source (reference: on)
  double scale_min = 0.8, scale_max = 1.2, scale_probability = 0.95; ///< reference's random scale
  int max_correspondences = 0;                                       ///< random subset per item when larger (0: all)
  /// Training pairs whose batch statistics are averaged into BN's running statistics after every
  /// epoch (0: keep the momentum-0.05 running averages). The pairs differ a lot in size and outlier
  /// ratio, so the last few hundred steps leave noisy running statistics; a plain average over
  /// many pairs makes the eval-mode network stable from epoch to epoch.
  int batch_norm_recalibration = 200;
  std::uint64_t seed = 0;
};

/// @brief Quality of the network on a set of (already augmented) pairs.
struct Evaluation {
  int pairs = 0;
  double bce = 0.0;
  ClassifierMetrics classifier;   ///< at probability 0.5
  double procrustes_recall = 0.0; ///< weighted Procrustes alone: RE < 15 deg and TE < 0.3 m
  double dgr_path_fraction = 0.0; ///< pairs whose clipped weights pass max(200, 0.05 N)
  double mean_inlier_ratio = 0.0;
};

/// @brief What an epoch did.
struct EpochReport {
  int epoch = 0;
  double learning_rate = 0.0;
  int steps = 0;
  double loss = 0.0, bce = 0.0, procrustes = 0.0; ///< means over the items of the epoch
  double procrustes_valid_fraction = 0.0;         ///< items that had a Procrustes loss
  double seconds = 0.0;
  Evaluation validation;
};

/// @brief Progress inside an epoch: steps done of total, running mean loss.
using StepProgress = std::function<void(int step, int steps, double mean_loss)>;

/// @brief Trains one network. Deterministic for a seed and the data, for a given thread count.
class Trainer {
public:
  Trainer(TrainOptions options, std::vector<CorrespondenceSet> training);

  /// @brief Starts from a seeded initialisation.
  void initialise();
  /// @brief Starts from the weights of a trained model (fine-tuning): a fresh optimiser, epoch 0.
  /// @throws sparse::ModelFileError when its architecture is not the options'.
  void initialiseFrom(const std::string& model_path);
  /// @brief Continues from a checkpoint written by saveCheckpoint() (network, optimiser, epoch).
  /// @throws std::runtime_error / sparse::ModelFileError when it does not match the options.
  void resume(const std::string& checkpoint_prefix);

  /// @brief Runs the next epoch (1-based epoch numbers), evaluating on `validation` afterwards.
  EpochReport runEpoch(const std::vector<CorrespondenceSet>& validation, const StepProgress& progress = {});
  int completedEpochs() const { return completed_epochs_; }

  /// @brief Re-estimates BN's running statistics as the plain average of the batch statistics of
  /// `count` training pairs (augmented like training, seeded).
  void recalibrateBatchNorm(int count);

  /// @brief Evaluates the network (eval mode) on pairs as given.
  Evaluation evaluate(const std::vector<CorrespondenceSet>& pairs) const;

  /// @brief Writes the model file with its metadata (voxel size, 'ones' input, training metadata).
  void saveModel(const std::string& path, const std::vector<std::pair<std::string, std::string>>& metadata) const;
  /// @brief Writes `<prefix>.pdgr` (network) and `<prefix>.state` (optimiser, epoch).
  void saveCheckpoint(const std::string& checkpoint_prefix) const;

  const sparse::ResUNet& network() const { return *network_; }
  const TrainOptions& options() const { return options_; }

private:
  struct Item;
  Item augment(const CorrespondenceSet& set, std::uint64_t stream) const;
  double trainStep(const std::vector<const CorrespondenceSet*>& batch, std::uint64_t step_stream, double* bce,
                   double* procrustes, int* valid);
  void makeOptimizer();

  TrainOptions options_;
  std::vector<CorrespondenceSet> training_;
  std::vector<std::vector<char>> labels_;
  std::shared_ptr<sparse::ResUNet> network_;
  std::unique_ptr<sparse::Optimizer> optimizer_;
  int completed_epochs_ = 0;
};

/// @brief Seeded rotated copies of pairs (whole-sphere rotation and a translation of up to 1 m of
/// the source; ground truth adjusted): "K seeded random rotations" of each validation source.
std::vector<CorrespondenceSet> rotatedCopies(const std::vector<CorrespondenceSet>& pairs, int rotations,
                                             std::uint64_t seed, bool include_original);

} // namespace train
} // namespace pcl_dgr

PCL_DGR_API_END
