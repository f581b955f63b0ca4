#pragma once
/// @file
/// @brief Batch normalisation over the rows of a sparse tensor (MinkowskiBatchNorm =
/// torch.nn.BatchNorm1d on the feature matrix), train and eval, forward and backward.

#include <pcl_dgr/sparse/parameter.h>
#include <pcl_dgr/sparse/sparse_tensor.h>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief What backward() needs from forward().
struct BatchNormCache {
  FeatureMatrix x_hat;        ///< normalised input (training mode)
  std::vector<float> inv_std; ///< 1 / sqrt(var + eps) per channel (batch or running)
  bool training = false;      ///< which statistics were used
};

/// @brief Batch normalisation layer with affine weight/bias and running statistics.
///
/// Training: batch mean and biased variance normalise; running = (1 - m) running + m batch with the
/// unbiased variance (PyTorch convention; for a single row the biased one). Eval: running statistics.
/// State-dict names "<name>.bn.weight|bias|running_mean|running_var" (ME naming).
class BatchNorm {
public:
  /// @brief @p name is the module name, e.g. "norm1" or "block1.norm2".
  BatchNorm(const std::string& name, int channels, float eps = 1e-5f, float momentum = 0.05f, bool allocate = true);

  /// @brief Channels.
  int channels() const { return channels_; }
  /// @brief Running-statistics momentum m.
  float momentum() const { return momentum_; }
  /// @brief Sets the running-statistics momentum.
  void setMomentum(float m) { momentum_ = m; }

  /// @brief Forward in training (batch statistics, updates running ones) or eval mode.
  /// @throws std::invalid_argument on a channel mismatch or an empty tensor in training mode.
  SparseTensor forward(const SparseTensor& x, bool training, BatchNormCache* cache = nullptr);
  /// @brief Eval-mode forward; const, so a shared layer serves concurrent inference.
  /// @param relu also apply ReLU (fused, one pass)
  SparseTensor forwardEval(const SparseTensor& x, BatchNormCache* cache = nullptr, bool relu = false) const;
  /// @brief Backward for the mode recorded in @p cache; accumulates weight/bias gradients.
  FeatureMatrix backward(const FeatureMatrix& grad_output, const BatchNormCache& cache);

  /// @brief Appends weight, bias (trainable) and running_mean, running_var (buffers).
  void collectParameters(std::vector<Parameter*>& out);

  Parameter weight;       ///< gamma
  Parameter bias;         ///< beta
  Parameter running_mean; ///< buffer
  Parameter running_var;  ///< buffer

private:
  /// The input's features, after checking that it has this layer's channels.
  const FeatureMatrix& checkedInput(const SparseTensor& x) const;
  int channels_;
  float eps_;
  float momentum_;
};

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
