#pragma once
/// @file
/// @brief The ResUNet of FCGF/DGR (model/resunet.py), configurable, with the exact ResUNetBN2C preset
/// and a compact CPU preset.

#include <pcl_dgr/sparse/basic_block.h>

#include <memory>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief Architecture of a ResUNet.
///
/// Level l (0..L-1) runs at tensor stride 2^l. Encoder: level 0 = conv1 (k = conv1_kernel) -> BN ->
/// BasicBlock (no ReLU between BN and block, as in the reference); level l >= 1 = strided conv ->
/// BN -> BasicBlock. Decoder, l = L-1 .. 1: transposed conv (stride 2^l -> 2^(l-1)) -> BN ->
/// BasicBlock, then concatenation [decoder | encoder skip of level l-1]. Head: 1x1 conv1_tr -> ReLU
/// -> 1x1 final with bias -> optional row normalisation (FCGF). The ReLUs the reference applies after
/// each block are no-ops (the block ends with ReLU) and are omitted.
struct ResUNetConfig {
  std::string name = "custom";       ///< preset name, informative ("ResUNetBN2C", "compact", ...)
  int dimension = 6;                 ///< D (6 for the inlier network, 3 for FCGF)
  int in_channels = 1;               ///< input feature channels
  int out_channels = 1;              ///< output channels (1 logit for the inlier network)
  int conv1_kernel = 3;              ///< kernel of conv1
  std::vector<int> encoder_channels; ///< E_l, one per level (ResUNetBN2C: 32, 64, 128, 256)
  std::vector<int> decoder_channels; ///< T_l, one per level; T_0 = conv1_tr output (BN2C: 64, 64, 64, 128)
  std::vector<int> block_kernels;    ///< per level l: kernel of the BasicBlocks that run at stride 2^l, i.e.
                                     ///< encoder block{l+1} and decoder block{l+2}_tr (BN2C: all 3)
  std::vector<int> down_kernels;     ///< per level 1..L-1 (L-1 entries): kernel of the strided conv into
                                     ///< the level and of the transposed conv out of it (BN2C: all 3)
  bool normalize_output = false;     ///< FCGF's F / (||F|| + 1e-8)
  float bn_eps = 1e-5f;              ///< BN epsilon
  float bn_momentum = 0.05f;         ///< BN running-statistics momentum (reference default 0.05)

  /// @brief Number of levels L.
  int levels() const { return static_cast<int>(encoder_channels.size()); }

  /// @brief Throws std::invalid_argument naming the first inconsistent field.
  void validate() const;

  /// @brief Trainable parameter count (BN running statistics excluded), without building the network.
  int64_t parameterCount() const;
  /// @brief Floats of all stored tensors (parameters + BN running statistics).
  int64_t storedFloatCount() const;

  /// @brief One-line text form, e.g. "name=compact;D=6;in=1;out=1;conv1=3;enc=16,32;..." (model files).
  std::string toString() const;
  /// @brief Parses toString(). @throws std::invalid_argument on a malformed string.
  static ResUNetConfig fromString(const std::string& text);

  /// @brief Field-wise equality.
  bool operator==(const ResUNetConfig& o) const;
  /// @brief Field-wise inequality.
  bool operator!=(const ResUNetConfig& o) const { return !(*this == o); }

  /// @brief The reference ResUNetBN2C: encoder 32/64/128/256, decoder 64/64/64/128, kernels 3.
  /// 6D inlier net: (6, 1, 1, 3) = 235,926,689 parameters; FCGF: (3, 1, 32, 7).
  static ResUNetConfig exactResUNetBN2C(int dimension, int in_channels, int out_channels, int conv1_kernel);

  /// @brief Compact CPU preset (see docs/sparse_engine.md for the measurements behind it).
  static ResUNetConfig compact(int dimension = 6, int in_channels = 1, int out_channels = 1, int conv1_kernel = 3);

  /// @brief The compact layout at half its width (3.7M parameters for the 6D inlier net): the shipped
  /// default model's network, as accurate as compact in our training runs at a quarter of the size.
  static ResUNetConfig small(int dimension = 6, int in_channels = 1, int out_channels = 1, int conv1_kernel = 3);
};

/// @brief ResUNet with forward, backward and parameter access.
///
/// Two forward paths: forward() records what backward() needs (a tape inside the network, so one
/// training forward at a time); infer() is const, keeps no state in the network and is safe to call
/// from several threads on one shared network (each call builds its own coordinate manager when the
/// inputs are distinct tensors). No batch dimension: one point set (one cloud pair) per call.
class ResUNet {
public:
  /// @brief Builds the layers of @p config; @p allocate false leaves tensors unallocated (model loading).
  explicit ResUNet(const ResUNetConfig& config, bool allocate = true);
  ~ResUNet();
  ResUNet(const ResUNet&) = delete;
  ResUNet& operator=(const ResUNet&) = delete;

  /// @brief Architecture.
  const ResUNetConfig& config() const { return config_; }

  /// @brief Kaiming-uniform kernels (PyTorch's default gain for ReLU, fan-in = K * Cin), BN weight 1,
  /// bias 0, running mean 0 / var 1, final bias 0. Deterministic for a seed.
  void initialize(uint64_t seed);

  /// @brief Forward recording the tape. @p training: BN uses batch statistics and updates running ones.
  /// Output rows are aligned with the input rows (stride-1 set of the input).
  /// @throws std::invalid_argument on a dimension/channel mismatch.
  SparseTensor forward(const SparseTensor& input, bool training);
  /// @brief forward() in the mode set by setTraining() (default: eval).
  SparseTensor forward(const SparseTensor& input) { return forward(input, training_); }
  /// @brief Mode used by forward(input).
  void setTraining(bool training) { training_ = training; }
  /// @brief Mode used by forward(input).
  bool isTraining() const { return training_; }

  /// @brief Eval-mode forward without a tape; const and thread-safe on a shared network.
  SparseTensor infer(const SparseTensor& input) const;

  /// @brief The kernel maps a forward asks the input's manager for, layer by layer; both forwards
  /// have them built up front (CoordinateManager::prepareKernelMaps()).
  std::vector<KernelMapRequest> kernelMapRequests() const;

  /// @brief Backward from d(loss)/d(output) (rows aligned with the output of the last forward()).
  /// Accumulates into the parameter gradients and returns d(loss)/d(input features).
  /// @throws std::logic_error without a preceding forward().
  FeatureMatrix backward(const FeatureMatrix& grad_output);

  /// @brief Zeroes (allocating if needed) the gradients of all trainable parameters.
  void zeroGrad();
  /// @brief Frees the tape of the last forward().
  void releaseTape();

  /// @brief Trainable parameters (for optimizers), in state-dict order.
  std::vector<Parameter*> parameters();
  /// @brief All stored tensors (parameters and BN running statistics) in state-dict order.
  std::vector<Parameter*> stateTensors();
  /// @brief All stored tensors, read-only.
  std::vector<const Parameter*> stateTensors() const;
  /// @brief Tensor by state-dict name, or null.
  Parameter* findTensor(const std::string& name);
  /// @brief Trainable parameter count.
  int64_t parameterCount() const;
  /// @brief Sets the BN momentum of every BN layer.
  void setBatchNormMomentum(float momentum);

private:
  struct Level {
    std::unique_ptr<Convolution> conv;
    std::unique_ptr<BatchNorm> norm;
    std::unique_ptr<BasicBlock> block;
  };
  struct Tape;

  void collect(std::vector<Parameter*>& out) const;

  ResUNetConfig config_;
  bool training_ = false;
  std::vector<Level> enc_;
  std::vector<Level> dec_; // index l = 1..L-1; dec_[0] unused
  std::unique_ptr<Convolution> conv1_tr_;
  std::unique_ptr<Convolution> final_;
  std::unique_ptr<Tape> tape_;
};

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
