#pragma once
/// @file The pluggable stage that scores each putative correspondence (DGR's 6D network slot).

#include <Eigen/Core>

#include <cmath>
#include <memory>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief Assigns every correspondence (source column i <-> target column i) a weight in [0, 1],
/// its estimated probability of being an inlier. Implementations: NoWeighting (sends every problem
/// to the safeguard), UniformWeighting, GroundTruthWeighting (oracle for tests and ablations) and
/// the learned 6D convolutional network (pcl::registration::CorrespondenceRejectorConvNet6D).
class InlierWeighting {
public:
  using Ptr = std::shared_ptr<InlierWeighting>;
  virtual ~InlierWeighting() = default;

  /// @brief Short name for logs and reports ("none", "uniform", "oracle", "convnet6d").
  virtual std::string name() const = 0;

  /// @brief Computes the weights.
  /// @param voxel_size the pipeline's voxel size: points are voxel representatives and their
  /// integer voxel coordinates floor(p / voxel_size) are what a 6D network sees
  /// @return false when this stage produces no weights (the caller then takes the safeguard path)
  /// @throws std::exception subclasses on failure (e.g. a model that cannot run)
  virtual bool computeWeights(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, double voxel_size,
                              std::vector<float>& weights) = 0;

  /// @brief Voxel size the stage was trained at (a learned model's), or 0 when any voxel size suits it.
  virtual double trainedVoxelSize() const { return 0.0; }
};

/// @brief The "no network" stage: produces no weights, so the pipeline always takes the safeguard.
class NoWeighting : public InlierWeighting {
public:
  std::string name() const override { return "none"; }
  bool computeWeights(const Eigen::Matrix3Xd&, const Eigen::Matrix3Xd&, double, std::vector<float>& weights) override
  {
    weights.clear();
    return false;
  }
};

/// @brief Weight 1 for every correspondence (DGR "without network" ablation).
class UniformWeighting : public InlierWeighting {
public:
  std::string name() const override { return "uniform"; }
  bool computeWeights(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd&, double,
                      std::vector<float>& weights) override
  {
    weights.assign(static_cast<size_t>(source.cols()), 1.0f);
    return true;
  }
};

/// @brief Oracle: weight 1 if ||T* x - y|| < radius under a known ground truth T*, else 0. The
/// reference labels training pairs the same way (radius 4 x voxel size).
class GroundTruthWeighting : public InlierWeighting {
public:
  /// @param ground_truth p_target = T* p_source
  /// @param radius_in_voxels inlier radius as a multiple of the pipeline's voxel size
  explicit GroundTruthWeighting(const Eigen::Matrix4d& ground_truth, double radius_in_voxels = 4.0)
      : ground_truth_(ground_truth), radius_in_voxels_(radius_in_voxels)
  {}
  std::string name() const override { return "oracle"; }
  bool computeWeights(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, double voxel_size,
                      std::vector<float>& weights) override
  {
    const double r2 = std::pow(radius_in_voxels_ * voxel_size, 2);
    weights.resize(static_cast<size_t>(source.cols()));
    for (Eigen::Index i = 0; i < source.cols(); ++i) {
      const Eigen::Vector3d moved =
          ground_truth_.topLeftCorner<3, 3>() * source.col(i) + ground_truth_.topRightCorner<3, 1>();
      weights[static_cast<size_t>(i)] = (moved - target.col(i)).squaredNorm() < r2 ? 1.0f : 0.0f;
    }
    return true;
  }
  /// @brief Changes the ground truth (e.g. for the next pair of a benchmark).
  void setGroundTruth(const Eigen::Matrix4d& ground_truth) { ground_truth_ = ground_truth; }

private:
  Eigen::Matrix4d ground_truth_;
  double radius_in_voxels_;
};

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
