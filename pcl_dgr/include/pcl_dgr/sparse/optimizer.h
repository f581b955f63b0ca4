#pragma once
/// @file
/// @brief SGD with momentum and weight decay, and Adam, with PyTorch's update rules; their state can
/// be saved and restored (checkpoints / resume).

#include <pcl_dgr/sparse/parameter.h>

#include <iosfwd>
#include <string>
#include <utility>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief Base class: a list of parameters, a learning rate and per-parameter state buffers.
class Optimizer {
public:
  /// @brief Optimises @p params (their gradients are read at step()).
  explicit Optimizer(std::vector<Parameter*> params, double lr);
  virtual ~Optimizer() = default;

  /// @brief One update from the current gradients. Parameters without a gradient are skipped.
  virtual void step() = 0;
  /// @brief Zeroes the parameters' gradients.
  void zeroGrad();
  /// @brief Learning rate.
  double learningRate() const { return lr_; }
  /// @brief Sets the learning rate (schedulers).
  void setLearningRate(double lr) { lr_ = lr; }
  /// @brief Optimised parameters.
  const std::vector<Parameter*>& params() const { return params_; }

  /// @brief Writes type, hyper-parameters, step counts and buffers (binary, little-endian).
  void saveState(std::ostream& out) const;
  /// @brief Restores what saveState() wrote. @throws std::runtime_error on a mismatch (type,
  /// parameter names or sizes) or a truncated stream.
  void loadState(std::istream& in);

protected:
  /// @brief "sgd" or "adam".
  virtual std::string type() const = 0;
  /// @brief Number of state buffers per parameter.
  virtual int buffersPerParam() const = 0;

  std::vector<Parameter*> params_;
  double lr_;
  std::vector<std::vector<std::vector<float>>> state_; ///< [param][buffer] (empty until first step)
  std::vector<int64_t> steps_;                         ///< per-parameter step count
};

/// @brief True when every gradient of @p params is finite: an update from a non-finite gradient
/// is skipped, as the reference skips it.
bool gradientsFinite(const std::vector<Parameter*>& params);

/// @brief torch.optim.SGD: g = grad + wd * p; buf = momentum * buf + (1 - dampening) * g (buf = g at
/// the first step); p -= lr * (nesterov ? g + momentum * buf : buf).
class SGD : public Optimizer {
public:
  /// @brief DGR trains with lr 0.1, momentum 0.8, weight decay 1e-4.
  SGD(std::vector<Parameter*> params, double lr, double momentum = 0.0, double weight_decay = 0.0,
      double dampening = 0.0, bool nesterov = false);
  void step() override;

private:
  std::string type() const override { return "sgd"; }
  int buffersPerParam() const override { return 1; }
  double momentum_, weight_decay_, dampening_;
  bool nesterov_;
};

/// @brief torch.optim.Adam (L2 weight decay added to the gradient, bias-corrected moments).
class Adam : public Optimizer {
public:
  /// @brief Adam with @p betas = (beta1, beta2) and @p eps.
  Adam(std::vector<Parameter*> params, double lr = 1e-3, std::pair<double, double> betas = {0.9, 0.999},
       double eps = 1e-8, double weight_decay = 0.0);
  void step() override;

private:
  std::string type() const override { return "adam"; }
  int buffersPerParam() const override { return 2; }
  double beta1_, beta2_, eps_, weight_decay_;
};

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
