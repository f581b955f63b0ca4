#pragma once
/// @file
/// @brief Point-wise operations: ReLU, sigmoid, channel concatenation and row normalisation, with
/// their backward functions.

#include <pcl_dgr/sparse/sparse_tensor.h>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief max(x, 0).
SparseTensor relu(const SparseTensor& x);
/// @brief Gradient of ReLU given its output: grad * (output > 0) (PyTorch's convention at 0).
FeatureMatrix reluBackward(const FeatureMatrix& grad_output, const FeatureMatrix& output);

/// @brief 1 / (1 + exp(-x)), numerically safe for large |x|.
FeatureMatrix sigmoid(const FeatureMatrix& x);
/// @brief Gradient of the sigmoid given its output s: grad * s * (1 - s).
FeatureMatrix sigmoidBackward(const FeatureMatrix& grad_output, const FeatureMatrix& output);

/// @brief Channel concatenation [a | b] of two tensors on the same coordinate set (ME.cat).
/// In the U-Net the decoder comes first and the encoder skip second.
/// @throws std::invalid_argument when the tensors do not share manager and stride.
SparseTensor concatenate(const SparseTensor& a, const SparseTensor& b);

/// @brief Row-wise F / (||F|| + eps) (FCGF's feature normalisation; eps = 1e-8 there).
FeatureMatrix normalizeRows(const FeatureMatrix& x, float eps = 1e-8f);
/// @brief Gradient of normalizeRows() given its input.
FeatureMatrix normalizeRowsBackward(const FeatureMatrix& grad_output, const FeatureMatrix& input, float eps = 1e-8f);

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
