#pragma once
/// @file
/// @brief The residual BasicBlock of ResUNet: conv -> BN -> ReLU -> conv -> BN -> (+ identity) -> ReLU.

#include <pcl_dgr/sparse/batch_norm.h>
#include <pcl_dgr/sparse/convolution.h>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief What BasicBlock::backward() needs.
struct BasicBlockCache {
  ConvolutionCache conv1, conv2;
  BatchNormCache norm1, norm2;
  FeatureMatrix output;
};

/// @brief FCGF/DGR BasicBlock (model/residual_block.py): inplanes == planes, stride 1, no
/// downsample branch, bias-free convolutions. Names "<name>.conv1", "<name>.norm1", ...
class BasicBlock {
public:
  /// @brief Block at coordinate dimension @p dimension with @p channels channels and kernel @p kernel_size.
  BasicBlock(const std::string& name, int dimension, int channels, int kernel_size, float bn_eps, float bn_momentum,
             bool allocate = true);

  /// @brief Forward (training mode updates BN running statistics).
  SparseTensor forward(const SparseTensor& x, bool training, BasicBlockCache* cache = nullptr);
  /// @brief Eval forward; const and thread-safe on a shared block.
  SparseTensor forwardEval(const SparseTensor& x) const;
  /// @brief Backward: accumulates parameter gradients, returns d(loss)/d(x).
  FeatureMatrix backward(const FeatureMatrix& grad_output, const BasicBlockCache& cache);
  /// @brief Appends the parameters in state-dict order.
  void collectParameters(std::vector<Parameter*>& out);
  /// @brief Appends the kernel maps forward() asks for at @p stride.
  void appendKernelMapRequests(int stride, std::vector<KernelMapRequest>& out) const;

  Convolution conv1; ///< first 3x3 convolution
  BatchNorm norm1;   ///< its BN
  Convolution conv2; ///< second convolution
  BatchNorm norm2;   ///< its BN (before the residual sum)
};

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
