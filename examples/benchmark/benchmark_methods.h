#pragma once
// The registration methods the benchmark compares, behind one interface.
#include "benchmark/benchmark_data.h"

#include <pcl_dgr/core/registration_confidence.h>
#include <pcl_dgr/core/stage_timer.h>

#include <memory>
#include <string>
#include <vector>

namespace pcl_dgr_bench {

/// What a method gets: the prepared clouds (the source already moved) and the problem.
struct MethodInput {
  const PreparedCloud& source;
  const PreparedCloud& target;
  Cloud::ConstPtr moved_source; ///< source voxels under the problem's motion (same order as features)
  const Problem& problem;
  double voxel_size;
  std::uint64_t seed;
};

/// What a method returns.
struct MethodOutput {
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity();
  bool converged = false;
  std::string path;                    ///< DGR: dgr/safeguard/none; peers: their name
  bool unguided = false;               ///< DGR: the safeguard ran without the network's weights
  double voxels_across = 0.0;          ///< DGR: the smaller cloud's size in voxels (the network's gate)
  pcl_dgr::core::StageTimings timings; ///< per stage, features excluded (they are shared)
  double seconds = 0.0;                ///< wall time of the method, features excluded
  /// DGR with the network: phi(w) of every putative correspondence and its ground-truth label
  /// (||T* x - y|| < 4 v, the training label), for the classifier's precision, recall and ROC.
  std::vector<float> scores;
  std::vector<char> labels;
  /// DGR: the putative correspondences, and how many lie within the inlier threshold (2 voxels)
  /// under the ground truth and under the estimate: where the default and the oracle differ, a
  /// true pose with more support than the estimate means the search missed it, one with less
  /// means the scoring preferred a wrong pose (-1: not measured).
  int correspondences = -1, gt_inliers = -1, pose_inliers = -1;
  /// DGR: the run's confidence in its pose and the measurements behind it (-1: not available).
  double confidence = -1.0;
  pcl_dgr::core::ConfidenceFeatures confidence_features;
};

/// A registration method under test.
class Method {
public:
  virtual ~Method() = default;
  virtual std::string name() const = 0;
  /// One-line description of the settings, for the report.
  virtual std::string settings() const = 0;
  virtual MethodOutput run(const MethodInput& input) const = 0;
  /// True if the method draws from process-global random state (rand(), Open3D's seed) and so
  /// must not run concurrently with itself to stay deterministic.
  virtual bool usesGlobalRandomState() const { return false; }
};

/// Names accepted by makeMethod(), in report order.
std::vector<std::string> methodNames();
/// The methods the benchmark runs when --methods is not given.
std::vector<std::string> defaultMethodNames();
/// Creates a method by name. @throws std::invalid_argument for unknown or unavailable names.
/// @brief name=value pairs for pcl_dgr_cli::setParameter() that every DGR variant applies to its preset.
using ParameterOverrides = std::vector<std::pair<std::string, std::string>>;
/// `preset`: the DGRParameters::preset() every DGR variant starts from (its voxel is the run's).
std::unique_ptr<Method> makeMethod(const std::string& name, const std::string& model_path,
                                   const ParameterOverrides& overrides = {}, const std::string& preset = "indoor");

// Implemented in benchmark_open3d.cpp when Open3D is found, else stubs report it unavailable.
bool open3dAvailable();
std::unique_ptr<Method> makeOpen3dMethod(const std::string& name);
/// Open3D's whole pipeline from two files (ReadPointCloud, VoxelDownSample, EstimateNormals,
/// ComputeFPFHFeature, then RANSAC or FGR with the tutorial settings). @return converged
bool runOpen3dFromFiles(const std::string& name, const std::string& source_path, const std::string& target_path,
                        double voxel_size, std::uint64_t seed, int threads, Eigen::Matrix4d& transform,
                        pcl_dgr::core::StageTimings& timings);

} // namespace pcl_dgr_bench
