#pragma once
/// @file
/// @brief A named float32 tensor of a network (weight, bias or BN running statistic) and its gradient.

#include <pcl_dgr/sparse/common.h>

#include <memory>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief A named float32 tensor owned by a layer, with its gradient.
///
/// The values either live in the parameter's own storage or in external memory (a memory-mapped
/// model file, kept alive by @ref bindExternal's owner) so that a 0.9 GB model is not copied into
/// anonymous memory. The gradient is allocated lazily: inference never pays for it.
class Parameter {
public:
  /// @brief Creates a parameter with the given ME state-dict name and shape.
  /// @param allocate false leaves the values unallocated until bound or @ref allocate is called.
  Parameter(std::string name, std::vector<int64_t> shape, bool trainable, bool allocate = true);

  Parameter(const Parameter&) = delete;
  Parameter& operator=(const Parameter&) = delete;

  /// @brief State-dict name, e.g. "block1.conv1.kernel" (MinkowskiEngine naming).
  const std::string& name() const { return name_; }
  /// @brief Shape, e.g. [K, Cin, Cout] for a convolution kernel.
  const std::vector<int64_t>& shape() const { return shape_; }
  /// @brief Number of elements (product of the shape).
  int64_t numel() const { return numel_; }
  /// @brief True for weights the optimizer updates; false for BN running statistics.
  bool trainable() const { return trainable_; }

  /// @brief Values for writing (numel floats). Null only for an unallocated, unbound parameter.
  ///
  /// Values bound to read-only external memory (a mapped model file) are first copied into own
  /// storage: copy-on-write per tensor, so inference on a mapped model never copies, and training it
  /// (optimizer steps, BN running statistics) copies only what it writes.
  float* data();
  /// @brief Values for reading (numel floats); never copies.
  const float* data() const { return external_ ? external_ : (storage_.empty() ? nullptr : storage_.data()); }
  /// @brief Same as the const data(), on a non-const parameter.
  const float* cdata() const { return data(); }
  /// @brief True when values exist (own or bound).
  bool isAllocated() const { return data() != nullptr || numel_ == 0; }

  /// @brief Allocates own zero-initialised storage (drops any external binding).
  void allocate();
  /// @brief Uses external read-only memory for the values; @p owner keeps that memory alive.
  void bindExternal(const float* data, std::shared_ptr<void> owner);
  /// @brief True while the values live in external memory (e.g. a mapped model file).
  bool isExternal() const { return external_ != nullptr; }

  /// @brief Gradient (numel floats), allocated and zeroed on first use.
  float* grad();
  /// @brief True once a gradient buffer exists.
  bool hasGrad() const { return !grad_.empty() || numel_ == 0; }
  /// @brief Gradient buffer; empty when never allocated.
  const std::vector<float>& gradBuffer() const { return grad_; }
  /// @brief Sets the gradient to zero (allocating it if needed).
  void zeroGrad();
  /// @brief Frees the gradient buffer.
  void releaseGrad();

private:
  std::string name_;
  std::vector<int64_t> shape_;
  int64_t numel_ = 0;
  bool trainable_ = true;
  std::vector<float> storage_;
  const float* external_ = nullptr;
  std::shared_ptr<void> owner_;
  std::vector<float> grad_;
};

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
