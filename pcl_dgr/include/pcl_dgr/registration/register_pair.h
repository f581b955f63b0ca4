#pragma once
/// @file The whole DGR pipeline for one pair of clouds given as plain arrays: scale, voxels,
/// descriptors, correspondences, weights, DGR path or safeguard, ICP, confidence. It knows nothing
/// of pcl::Registration: pcl::DGRRegistration translates its members into this call, and
/// multi-way registration calls it directly.

#include <pcl_dgr/core/dgr_solver.h>
#include <pcl_dgr/core/inlier_weighting.h>
#include <pcl_dgr/frontend/fcgf_features.h>
#include <pcl_dgr/frontend/feature_matching.h>
#include <pcl_dgr/frontend/point_view.h>
#include <pcl_dgr/registration/dgr_parameters.h>
#include <pcl_dgr/registration/dgr_result.h>

#include <Eigen/Core>

#include <functional>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {

/// @brief Descriptors of the points at `rows` (indices into the cloud), one row each, and
/// `valid[k] = 0` for a row that is not usable (any non-finite value).
using DescriptorRows = std::function<frontend::FeatureMatrix(const pcl::Indices& rows, std::vector<char>& valid)>;

/// @brief The rows of a descriptor matrix (one row per point), a row usable when all of it is
/// finite. The matrix must outlive the calls.
DescriptorRows descriptorRowsOf(const frontend::FeatureMatrix& descriptors);

/// @brief One cloud of a pair, read in place.
struct PairCloud {
  frontend::PointView points;  ///< x, y, z per point; non-finite points are skipped
  frontend::PointView normals; ///< optional, one per point (DGRParameters::front_end.use_input_normals)
  Eigen::Vector3f sensor_origin = Eigen::Vector3f::Zero(); ///< for NormalOrientation::SensorOrigin
  /// Optional: only these points take part (every index reported stays an index into `points`).
  const pcl::Indices* indices = nullptr;
  /// Optional: the caller's descriptors, one per point; FPFH on the voxels when empty.
  DescriptorRows descriptors;
};

/// @brief What the prerejective safeguard is given: the voxel points (indices into the clouds),
/// their descriptors and which of them are usable.
struct PrerejectiveRequest {
  const pcl::Indices& source_points;
  const pcl::Indices& target_points;
  const frontend::FeatureMatrix& source_descriptors;
  const frontend::FeatureMatrix& target_descriptors;
  const std::vector<char>& source_valid;
  const std::vector<char>& target_valid;
  double voxel_size;
  const DGRParameters& parameters;
};
/// @brief SafeguardMethod::Prerejective runs PCL's SampleConsensusPrerejective, which needs the
/// caller's point and descriptor types; pcl::DGRRegistration supplies it.
using PrerejectiveSafeguard = std::function<core::SafeguardOutcome(const PrerejectiveRequest&)>;

/// @brief Everything besides the clouds and the parameters.
struct PairContext {
  /// The weighting stage; null: none (the safeguard decides every pair).
  core::InlierWeighting* weighting = nullptr;
  /// A pose other than the identity competes with the estimate (SampleConsensusPrerejective's
  /// rule): the one with more point inliers is kept.
  Eigen::Matrix4d guess = Eigen::Matrix4d::Identity();
  PrerejectiveSafeguard prerejective;
  /// The FCGF network when `front_end.descriptor` is FCGF; null: the one shipped in the library.
  frontend::FcgfNetwork::Ptr fcgf;
};

/// @brief Registers `source` onto `target` (p_target = T p_source).
///
/// Bad input ends with `path == RegistrationPath::None`, the identity and the reason in
/// `message`; a pose that its own evidence does not trust is returned with `converged == false`
/// and the reasons appended to `message`.
DGRResult registerPair(const PairCloud& source, const PairCloud& target, const DGRParameters& parameters,
                       const PairContext& context = {});

/// @brief For every pose, the indices (among `source.indices`, all points when null) of the finite
/// source points whose nearest finite target point lies within `threshold` under the pose:
/// SampleConsensusPrerejective's inliers.
std::vector<pcl::Indices> countPointInliers(const PairCloud& source, const PairCloud& target, double threshold,
                                            const std::vector<Eigen::Matrix4d>& poses);

} // namespace pcl_dgr

PCL_DGR_API_END
