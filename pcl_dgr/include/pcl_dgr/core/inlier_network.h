#pragma once
/// @file DGR's 6D inlier network on putative correspondences: the 6D tensor, the forward pass,
/// and the weighting stage built on it.

#include <pcl_dgr/core/inlier_weighting.h>
#include <pcl_dgr/sparse/model_file.h>
#include <pcl_dgr/sparse/sparse_tensor.h>

#include <Eigen/Core>

#include <cmath>
#include <memory>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief The 6D input of the inlier network for a set of correspondences.
///
/// Row coordinates are [floor(x/v), floor(y/v)] (reference 1.6: integer voxel indices of both
/// endpoints, each in its own frame), features are ones. Correspondences that share a 6D
/// coordinate (possible when the source is not voxelised at v) share one row: `row_of[i]` is the
/// tensor row of correspondence i.
struct CorrespondenceTensor {
  sparse::SparseTensor tensor;
  std::vector<std::int64_t> row_of;
};

/// @brief Builds the 6D tensor. @throws std::invalid_argument for non-finite points, a non-positive
/// voxel size, or coordinates beyond the engine's range.
CorrespondenceTensor buildCorrespondenceTensor(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                               double voxel_size);

/// @brief A loaded 6D inlier network (ResUNet with D = 6, one input and one output channel).
/// Inference is const and safe to call from several threads.
class InlierNetwork {
public:
  using Ptr = std::shared_ptr<const InlierNetwork>;

  /// @brief Wraps a loaded model file. @throws sparse::ModelFileError if it is not a 6D inlier
  /// network with 'ones' input features.
  explicit InlierNetwork(sparse::ModelFile model);
  /// @brief Loads a model file. @throws sparse::ModelFileError with a message naming the problem.
  static Ptr load(const std::string& path);
  /// @brief Loads a model held in memory (e.g. embedded in the library). With @p static_buffer the
  /// buffer must outlive the network and stay unchanged: its weights are then used in place.
  static Ptr fromMemory(const void* data, std::size_t size, bool static_buffer = false);

  /// @brief Inlier logit of each correspondence (column i of source <-> column i of target).
  std::vector<float> logits(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, double voxel_size) const;
  /// @brief sigmoid(logits): the inlier probability of each correspondence.
  std::vector<float> probabilities(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                   double voxel_size) const;

  const sparse::ModelMetadata& metadata() const { return model_.metadata(); }
  const sparse::ResUNet& network() const { return *model_.network(); }

private:
  sparse::ModelFile model_;
};

/// @brief The DGR weighting stage: inlier probabilities from the 6D network.
class ConvNet6DWeighting : public InlierWeighting {
public:
  explicit ConvNet6DWeighting(InlierNetwork::Ptr network) : network_(std::move(network)) {}
  std::string name() const override { return "convnet6d"; }
  bool computeWeights(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, double voxel_size,
                      std::vector<float>& weights) override
  {
    weights = network_->probabilities(source, target, voxel_size);
    return true;
  }
  const InlierNetwork::Ptr& network() const { return network_; }
  double trainedVoxelSize() const override { return network_->metadata().voxel_size; }

private:
  InlierNetwork::Ptr network_;
};

/// @brief Numerically stable sigmoid.
inline float sigmoid(float x) { return x >= 0.0f ? 1.0f / (1.0f + std::exp(-x)) : std::exp(x) / (1.0f + std::exp(x)); }

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
