#pragma once
/// @file
/// @brief Sparse convolution (hypercube kernel, stride 1 or 2), transposed convolution and 1x1
/// convolution, forward and backward, following MinkowskiEngine's conventions.

#include <pcl_dgr/sparse/parameter.h>
#include <pcl_dgr/sparse/sparse_tensor.h>

#include <string>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief Shape of a convolution layer.
struct ConvolutionSpec {
  int dimension = 3;       ///< coordinate dimension D
  int in_channels = 1;     ///< Cin
  int out_channels = 1;    ///< Cout
  int kernel_size = 3;     ///< odd hypercube size k
  int stride = 1;          ///< 1 or 2 (any power of two works)
  bool transposed = false; ///< transposed (up-sampling) convolution
  bool bias = false;       ///< add a bias of shape [1, Cout]
};

/// @brief What backward() needs from forward(): the layer input (shares its features, no copy).
struct ConvolutionCache {
  SparseTensor input;
};

/// @brief Gathers rows of @p X per kernel offset, multiplies by the offset's weight and scatters into
/// @p Y: Y[dst] += X[src] * W_k (or * W_k^T when @p transpose_weights), offsets summed in index order.
///
/// @p weights holds pairs.volume() matrices of @p a x @p b floats (b x a when transposed); X has a
/// (or b) columns. Threads own disjoint ranges of output rows (each output row appears at most once
/// per offset), so the result does not depend on the number of threads. Offsets with no pairs never
/// read their weights.
void sparseConvolutionAccumulate(const PairList& pairs, const FeatureMatrix& X, const float* weights, int a, int b,
                                 bool transpose_weights, FeatureMatrix& Y);

/// @brief dW_k += sum over the pairs of offset k of X[src]^T * G[dst] (weights laid out [K, cx, cg]).
///
/// Work is split into tasks of fixed size (an offset, or a fixed-size chunk of a large offset) whose
/// partial sums are combined in task order: deterministic for any number of threads.
void sparseConvolutionWeightGrad(const PairList& pairs, const FeatureMatrix& X, const FeatureMatrix& G, float* dW);

/// @brief Sparse convolution layer (MinkowskiConvolution / MinkowskiConvolutionTranspose).
///
/// Conventions (reference section 2.4): kernel [K, Cin, Cout] (or [Cin, Cout] for a 1x1 stride-1
/// convolution), out[u] = sum_k in[u + o_k * s_in] * W[k] (cross-correlation, offsets scaled by the
/// input tensor stride, axis 0 fastest in k). A strided convolution outputs floor(c / s_out) * s_out;
/// a transposed one writes onto the existing set at the finer stride, using the transpose of the
/// strided map between the two sets.
class Convolution {
public:
  /// @brief A layer named @p name (state-dict prefix, e.g. "block1.conv1"); weights zero until set.
  Convolution(const std::string& name, const ConvolutionSpec& spec, bool allocate = true);

  /// @brief Layer shape.
  const ConvolutionSpec& spec() const { return spec_; }
  /// @brief True for a 1x1 stride-1 non-transposed layer (dense matrix product, 2-D kernel).
  bool isPointwise() const { return pointwise_; }
  /// @brief Kernel, named "<name>.kernel".
  Parameter& weight() { return weight_; }
  /// @brief Kernel, named "<name>.kernel".
  const Parameter& weight() const { return weight_; }
  /// @brief Bias "<name>.bias" ([1, Cout]); zero-sized when the layer has none.
  Parameter& bias() { return bias_; }
  /// @brief Bias "<name>.bias" ([1, Cout]); zero-sized when the layer has none.
  const Parameter& bias() const { return bias_; }

  /// @brief Forward. Thread-safe on a shared layer as long as each thread uses its own manager.
  /// @param cache if not null, filled for backward().
  /// @throws std::invalid_argument on channel or dimension mismatch, or when a transposed
  /// convolution has no coordinate set at the target stride.
  SparseTensor forward(const SparseTensor& input, ConvolutionCache* cache = nullptr) const;

  /// @brief Backward: accumulates the kernel (and bias) gradients and returns d(loss)/d(input).
  FeatureMatrix backward(const FeatureMatrix& grad_output, const ConvolutionCache& cache);

  /// @brief Appends the layer's parameters (kernel, then bias if any).
  void collectParameters(std::vector<Parameter*>& out);

  /// @brief Appends the kernel map forward() asks for on an input at @p input_stride (none for a
  /// pointwise layer), so that a network can have the maps built up front.
  void appendKernelMapRequest(int input_stride, std::vector<KernelMapRequest>& out) const;

private:
  ConvolutionSpec spec_;
  bool pointwise_;
  int64_t volume_;
  Parameter weight_;
  Parameter bias_;
};

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
