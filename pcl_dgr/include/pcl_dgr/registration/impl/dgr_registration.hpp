#pragma once

#include <pcl_dgr/core/candidate_pool_safeguard.h>
#include <pcl_dgr/core/point_to_point_icp.h>
#include <pcl_dgr/core/radius_grid.h>
#include <pcl_dgr/frontend/front_end.h>
#include <pcl_dgr/omp_threads.h>
#include <pcl_dgr/registration/default_weighting.h>
#include <pcl_dgr/registration/dgr_registration.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/registration/sample_consensus_prerejective.h>
#include <pcl/search/kdtree.h>
#include <pcl_dgr/frontend/cloud_scale.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <type_traits>


namespace pcl {

namespace dgr_detail {

/// The target search tree pcl::Registration::initCompute() builds on every align(): DGR never
/// searches it, so the k-d tree is built only if someone does (getFitnessScore()).
template <typename PointT>
class LazyKdTree : public pcl::search::KdTree<PointT> {
public:
  using Base = pcl::search::KdTree<PointT>;
  using Base::nearestKSearch;
  using Base::radiusSearch;
  using typename Base::IndicesConstPtr;
  using typename Base::PointCloudConstPtr;

  void setInputCloud(const PointCloudConstPtr& cloud, const IndicesConstPtr& indices = IndicesConstPtr()) override
  {
    std::lock_guard<std::mutex> lock(mutex_);
    this->input_ = cloud;
    this->indices_ = indices;
    built_ = false;
  }
  int nearestKSearch(const PointT& point, int k, pcl::Indices& k_indices,
                     std::vector<float>& k_sqr_distances) const override
  {
    build();
    return Base::nearestKSearch(point, k, k_indices, k_sqr_distances);
  }
  int radiusSearch(const PointT& point, double radius, pcl::Indices& k_indices, std::vector<float>& k_sqr_distances,
                   unsigned int max_nn = 0) const override
  {
    build();
    return Base::radiusSearch(point, radius, k_indices, k_sqr_distances, max_nn);
  }

private:
  void build() const
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!built_ && this->input_) {
      const_cast<LazyKdTree*>(this)->Base::setInputCloud(this->input_, this->indices_);
      built_ = true;
    }
  }
  mutable std::mutex mutex_;
  mutable bool built_ = false;
};

template <typename PointT>
Eigen::Matrix3Xd gatherPoints(const pcl::PointCloud<PointT>& cloud, const std::vector<int>& indices)
{
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(indices.size()));
  for (std::size_t k = 0; k < indices.size(); ++k)
    m.col(static_cast<Eigen::Index>(k)) = cloud[indices[k]].getVector3fMap().template cast<double>();
  return m;
}

template <typename PointT>
Eigen::Matrix3Xd gatherAll(const pcl::PointCloud<PointT>& cloud)
{
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(cloud.size()));
  for (std::size_t k = 0; k < cloud.size(); ++k)
    m.col(static_cast<Eigen::Index>(k)) = cloud[k].getVector3fMap().template cast<double>();
  return m;
}

/// The finite points of `cloud` among `indices` (all when null), as columns, with their indices.
template <typename PointT>
Eigen::Matrix3Xd gatherFinite(const pcl::PointCloud<PointT>& cloud, const pcl::Indices* indices, pcl::Indices& kept)
{
  kept.clear();
  const std::size_t n = indices ? indices->size() : cloud.size();
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = indices ? (*indices)[k] : static_cast<pcl::index_t>(k);
    const PointT& p = cloud[static_cast<std::size_t>(i)];
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      kept.push_back(i);
  }
  return gatherPoints(cloud, kept);
}

/// Largest |coordinate| and largest bounding-box side of a cloud's finite points.
template <typename PointT>
std::pair<double, double> extentAndSide(const pcl::PointCloud<PointT>& cloud)
{
  double extent = 0.0;
  Eigen::Array3d lo = Eigen::Array3d::Constant(std::numeric_limits<double>::max()), hi = -lo;
  for (const auto& p : cloud.points)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) {
      const Eigen::Array3d q(p.x, p.y, p.z);
      lo = lo.min(q);
      hi = hi.max(q);
      extent = std::max(extent, q.abs().maxCoeff());
    }
  return {extent, (hi >= lo).all() ? (hi - lo).maxCoeff() : 0.0};
}

/// ICP levels from a coarse voxel to a fine one: coarse / 2, coarse / 4, ... while more than 1.5x
/// the fine voxel, then the fine voxel itself.
inline std::vector<double> fineIcpLevels(double coarse, double fine)
{
  std::vector<double> levels;
  for (double v = coarse / 2.0; v > 1.5 * fine; v /= 2.0)
    levels.push_back(v);
  levels.push_back(fine);
  return levels;
}

/// Indices (among `indices`, all when null) of the source points whose nearest target point lies
/// within `threshold` under `pose`: SampleConsensusPrerejective's inliers.
template <typename PointSource>
pcl::Indices pointInliers(const pcl::PointCloud<PointSource>& source, const pcl::Indices* indices,
                          const pcl_dgr::core::RadiusGrid& target_grid, const Eigen::Matrix4d& pose)
{
  pcl::Indices kept;
  const Eigen::Matrix3Xd pts = gatherFinite(source, indices, kept);
  const Eigen::Matrix3d R = pose.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = pose.topRightCorner<3, 1>();
  std::vector<char> inlier(kept.size(), 0);
#pragma omp parallel for schedule(static)
  for (Eigen::Index k = 0; k < pts.cols(); ++k)
    inlier[static_cast<std::size_t>(k)] = target_grid.nearest(R * pts.col(k) + t) >= 0;
  pcl::Indices out;
  for (std::size_t k = 0; k < kept.size(); ++k)
    if (inlier[k])
      out.push_back(kept[k]);
  return out;
}

template <typename PointT>
void transformCloud(const pcl::PointCloud<PointT>& in, pcl::PointCloud<PointT>& out, const Eigen::Matrix4f& T)
{
  if constexpr (pcl::traits::has_normal_v<PointT>)
    pcl::transformPointCloudWithNormals(in, out, T);
  else
    pcl::transformPointCloud(in, out, T);
}

} // namespace dgr_detail

#define PCL_DGR_TPL template <typename PointSource, typename PointTarget, typename FeatureT>
#define PCL_DGR_CLASS DGRRegistration<PointSource, PointTarget, FeatureT>

PCL_DGR_TPL
PCL_DGR_CLASS::DGRRegistration() : DGRRegistration(pcl_dgr::DGRParameters::automatic()) {}

PCL_DGR_TPL
PCL_DGR_CLASS::DGRRegistration(const pcl_dgr::DGRParameters& parameters) : weighting_(pcl_dgr::defaultWeighting())
{
  reg_name_ = "DGRRegistration";
  this->setSearchMethodTarget(pcl::make_shared<dgr_detail::LazyKdTree<PointTarget>>());
  setParameters(parameters);
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setParameters(const pcl_dgr::DGRParameters& parameters)
{
  parameters_ = parameters;
  max_iterations_ = parameters.ransac_max_hypotheses;
  corr_dist_threshold_ =
      parameters.inlier_threshold > 0.0 ? parameters.inlier_threshold : std::sqrt(std::numeric_limits<double>::max());
}

PCL_DGR_TPL
pcl_dgr::DGRParameters PCL_DGR_CLASS::getParameters() const
{
  // The base classes' setters write these two members; PCL's default distance (sqrt of the
  // largest double, "everything is an inlier") means "not given": the threshold follows the voxel.
  pcl_dgr::DGRParameters P = parameters_;
  P.ransac_max_hypotheses = max_iterations_;
  P.inlier_threshold = std::isfinite(corr_dist_threshold_) && corr_dist_threshold_ > 0.0 && corr_dist_threshold_ < 1e30
                           ? corr_dist_threshold_
                           : 0.0;
  return P;
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setInputSource(const PointCloudSourceConstPtr& cloud)
{
  this->source_cloud_updated_ = true;
  pcl::PCLBase<PointSource>::setInputCloud(cloud);
  if (user_indices_)
    applyIndices();
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setIndices(const IndicesPtr& indices)
{
  user_indices_ = indices;
  applyIndices();
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setIndices(const IndicesConstPtr& indices)
{
  user_indices_ = indices ? pcl::make_shared<pcl::Indices>(*indices) : IndicesPtr();
  applyIndices();
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setIndices(const PointIndicesConstPtr& indices)
{
  user_indices_ = indices ? pcl::make_shared<pcl::Indices>(indices->indices) : IndicesPtr();
  applyIndices();
}

PCL_DGR_TPL
void PCL_DGR_CLASS::applyIndices()
{
  bad_indices_.clear();
  if (!user_indices_) {
    pcl::PCLBase<PointSource>::setIndices(IndicesPtr());
    return;
  }
  if (!input_) { // checked again when the source arrives
    pcl::PCLBase<PointSource>::setIndices(user_indices_);
    return;
  }
  auto valid = pcl::make_shared<pcl::Indices>();
  valid->reserve(user_indices_->size());
  for (const auto i : *user_indices_) {
    if (i >= 0 && static_cast<std::size_t>(i) < input_->size())
      valid->push_back(i);
    else if (bad_indices_.empty())
      bad_indices_ = "setIndices() holds index " + std::to_string(i) + ", outside the source cloud of " +
                     std::to_string(input_->size()) + " points";
  }
  pcl::PCLBase<PointSource>::setIndices(bad_indices_.empty() ? user_indices_ : valid);
}

PCL_DGR_TPL
void PCL_DGR_CLASS::setInputTarget(const PointCloudTargetConstPtr& cloud)
{
  target_ = cloud;
  this->target_cloud_updated_ = true;
}

PCL_DGR_TPL
void PCL_DGR_CLASS::fail(const std::string& message)
{
  converged_ = false;
  final_transformation_.setIdentity();
  transformation_.setIdentity();
  result_.converged = false;
  result_.path = pcl_dgr::core::RegistrationPath::None;
  result_.transformation.setIdentity();
  result_.message = message;
  PCL_ERROR("[pcl::%s::computeTransformation] %s\n", reg_name_.c_str(), message.c_str());
}

PCL_DGR_TPL
double PCL_DGR_CLASS::coarseVoxelSize(const pcl_dgr::DGRParameters& P, double automatic_voxel) const
{
  if (!P.coarse_to_fine || !P.downsample || !P.use_icp || P.icp_max_iterations <= 0 || !weighting_)
    return 0.0;
  return automatic_voxel > 0.0 && P.voxel_size * P.max_voxel_ratio < automatic_voxel ? automatic_voxel : 0.0;
}

PCL_DGR_TPL
std::vector<pcl::Indices> PCL_DGR_CLASS::countInliers(const InlierQuery& q,
                                                      const std::vector<Eigen::Matrix4d>& poses) const
{
  pcl::Indices kept;
  const pcl_dgr::core::RadiusGrid grid(dgr_detail::gatherFinite(*q.target, nullptr, kept), q.threshold);
  std::vector<pcl::Indices> inliers;
  for (const Eigen::Matrix4d& pose : poses)
    inliers.push_back(dgr_detail::pointInliers(*q.source, q.use_subset ? &q.subset : nullptr, grid, pose));
  return inliers;
}

PCL_DGR_TPL
const pcl::Indices& PCL_DGR_CLASS::getInliers() const
{
  if (!inliers_ready_) {
    inliers_ = std::move(countInliers(inlier_query_, {inlier_query_.pose}).front());
    inliers_ready_ = true;
  }
  return inliers_;
}

PCL_DGR_TPL
void PCL_DGR_CLASS::computeTransformation(PointCloudSource& output, const Matrix4& guess)
{
  using pcl_dgr::core::RegistrationPath;
  using pcl_dgr::core::ScopedStageTimer;
  namespace fe = pcl_dgr::frontend;

  result_ = pcl_dgr::DGRResult{};
  inliers_.clear();
  inliers_ready_ = true; // none until a pose exists
  inlier_query_ = InlierQuery{};
  nr_iterations_ = 0;
  ScopedStageTimer total_timer(result_.timings, "total");
  pcl_dgr::DGRParameters P = getParameters(); // the global stage's parameters
  const pcl_dgr::ScopedOmpThreads threads(P.num_threads);

  if (const std::string problem = P.validate(); !problem.empty())
    return fail("invalid parameters: " + problem);
  if (!input_ || input_->empty())
    return fail("the source cloud is empty");
  if (!target_ || target_->empty())
    return fail("the target cloud is empty");
  if (!guess.allFinite())
    return fail("the initial guess is not finite");
  if (source_features_ && source_features_->size() != input_->size())
    return fail("mismatched feature count: " + std::to_string(source_features_->size()) + " source features for " +
                std::to_string(input_->size()) + " source points");
  if (target_features_ && target_features_->size() != target_->size())
    return fail("mismatched feature count: " + std::to_string(target_features_->size()) + " target features for " +
                std::to_string(target_->size()) + " target points");
  if (static_cast<bool>(source_features_) != static_cast<bool>(target_features_))
    return fail("features were given for only one of the two clouds");
  if constexpr (!std::is_same_v<FeatureT, pcl::FPFHSignature33>) {
    if (!source_features_)
      return fail("descriptors of this type cannot be computed internally: call setSourceFeatures() and "
                  "setTargetFeatures()");
  }

  // setIndices(): only those source points take part; every index reported stays an index into input_.
  if (user_indices_)
    applyIndices(); // the caller may have changed the vector since
  if (!bad_indices_.empty())
    return fail(bad_indices_);
  const pcl::Indices* subset = indices_ && !this->fake_indices_ ? indices_.get() : nullptr;
  if (subset) {
    for (const auto i : *subset)
      if (i < 0 || static_cast<std::size_t>(i) >= input_->size())
        return fail("setIndices() holds index " + std::to_string(i) + ", outside the source cloud of " +
                    std::to_string(input_->size()) + " points");
    if (subset->empty())
      return fail("setIndices() selects no source point");
  }
  const PointCloudSourceConstPtr source_points =
      subset ? PointCloudSourceConstPtr(pcl::make_shared<PointCloudSource>(*input_, *subset)) : input_;
  const auto toInput = [&](pcl::index_t k) { return subset ? (*subset)[static_cast<std::size_t>(k)] : k; };

  // The scale of the clouds, read off their points: the working voxel when none is given, the
  // voxel a finer one is refined from (coarse_to_fine), and how many voxels the network sees.
  fe::CloudScale source_scale, target_scale;
  double automatic_voxel = 0.0;
  {
    ScopedStageTimer t(result_.timings, "scale");
    source_scale = fe::measureCloudScale(*source_points);
    target_scale = fe::measureCloudScale(*target_);
    fe::VoxelChoice choice;
    choice.voxels_across = P.automatic_voxels_across;
    choice.preferred_voxel = weighting_ ? weighting_->trainedVoxelSize() : 0.0;
    choice.snap_ratio = P.max_voxel_ratio;
    automatic_voxel = fe::chooseVoxelSize(source_scale, target_scale, choice);
  }
  result_.automatic_voxel_size = automatic_voxel;
  if (P.voxel_size == 0.0) {
    if (!(automatic_voxel > 0.0))
      return fail("no voxel size can be read off the clouds (each needs at least 4 distinct finite points): "
                  "set one with setVoxelSize()");
    P.voxel_size = automatic_voxel;
  }
  const double fine_voxel = P.voxel_size; // the working voxel: the final ICP runs at it
  result_.voxel_size = fine_voxel;

  // Coordinates must fit the integer voxel grid (and the network's 6D grid) at this voxel size.
  {
    const auto [src_extent, src_side] = dgr_detail::extentAndSide(*source_points);
    const auto [tgt_extent, tgt_side] = dgr_detail::extentAndSide(*target_);
    const double extent = std::max(src_extent, tgt_extent);
    if (extent / fine_voxel > pcl_dgr::frontend::kMaxVoxelIndex) {
      std::ostringstream reason;
      reason << "coordinates up to " << extent << " m at a voxel size of " << fine_voxel
             << " m exceed the voxel grid (at most " << pcl_dgr::frontend::kMaxVoxelIndex
             << " voxels from the origin): move the clouds nearer the origin or use a larger voxel size";
      return fail(reason.str());
    }
    // A cloud without two distinct finite points is reported after voxelisation, with the counts.
    if (std::min(src_side, tgt_side) > 0.0 && std::min(src_side, tgt_side) < 2.0 * fine_voxel) {
      std::ostringstream reason;
      reason << "the voxel size " << fine_voxel << " m is too large for the clouds (source " << src_side
             << " m, target " << tgt_side << " m across): each needs several voxels across; use a smaller voxel size";
      return fail(reason.str());
    }
  }

  // 1. Voxel downsampling (first point per voxel, as the reference), at the voxel size where the
  // pose is found: the working one, or for fine voxels the learned weighting's own (coarse to fine).
  pcl::Indices src_keep, tgt_keep; // src_keep: into source_points
  {
    ScopedStageTimer t(result_.timings, "voxelize");
    if (const double coarse = coarseVoxelSize(P, automatic_voxel); coarse > 0.0) {
      src_keep = fe::voxelDownsampleIndices(*source_points, coarse);
      tgt_keep = fe::voxelDownsampleIndices(*target_, coarse);
      if (std::min(src_keep.size(), tgt_keep.size()) >= static_cast<std::size_t>(P.coarse_min_points))
        P.voxel_size = coarse;
    }
    if (P.voxel_size == fine_voxel) {
      if (P.downsample) {
        src_keep = fe::voxelDownsampleIndices(*source_points, fine_voxel);
        tgt_keep = fe::voxelDownsampleIndices(*target_, fine_voxel);
      } else {
        src_keep = fe::finiteIndices(*source_points);
        tgt_keep = fe::finiteIndices(*target_);
      }
    }
  }
  const double voxel = P.voxel_size;
  const bool coarse_to_fine = voxel != fine_voxel;
  result_.global_voxel_size = voxel;
  result_.num_source_points = src_keep.size();
  result_.num_target_points = tgt_keep.size();
  if (src_keep.size() < 3 || tgt_keep.size() < 3)
    return fail("too few finite points after voxel downsampling (source " + std::to_string(src_keep.size()) +
                ", target " + std::to_string(tgt_keep.size()) + ", need at least 3 each)");
  pcl::Indices src_input(src_keep.size()); // src_keep as indices into input_
  for (std::size_t k = 0; k < src_keep.size(); ++k)
    src_input[k] = toInput(src_keep[k]);
  auto src_voxels = pcl::make_shared<PointCloudSource>(*input_, src_input);
  auto tgt_voxels = pcl::make_shared<PointCloudTarget>(*target_, tgt_keep);

  // 2. Descriptors: the user's (one per input point), or FPFH on the voxels, whose normals are
  // oriented by a rule that does not depend on the frame unless the parameters say otherwise.
  typename FeatureCloud::Ptr src_features, tgt_features;
  std::vector<char> src_valid, tgt_valid;
  std::vector<Eigen::Vector3f> tgt_normals; // for the confidence: how well the overlap constrains the pose
  fe::FeatureMatrix src_desc, tgt_desc;
  if (source_features_) {
    src_features = pcl::make_shared<FeatureCloud>(*source_features_, src_input);
    tgt_features = pcl::make_shared<FeatureCloud>(*target_features_, tgt_keep);
    try {
      src_desc = fe::toFeatureMatrix(*src_features, &src_valid);
      tgt_desc = fe::toFeatureMatrix(*tgt_features, &tgt_valid);
      ScopedStageTimer t(result_.timings, "normals"); // FPFH computes them on the way otherwise
      tgt_normals = fe::voxelNormals<PointTarget>(*tgt_voxels, P.normal_radius_factor * voxel);
    } catch (const std::exception& e) {
      return fail(e.what());
    }
  } else if constexpr (std::is_same_v<FeatureT, pcl::FPFHSignature33>) {
    const fe::FpfhOptions fo = P.frontEndOptions().fpfh();
    try {
      {
        ScopedStageTimer t(result_.timings, "features_source");
        src_features = fe::computeFpfh<PointSource>(src_voxels, fo, &src_valid, &src_desc);
      }
      {
        ScopedStageTimer t(result_.timings, "features_target");
        tgt_features = fe::computeFpfh<PointTarget>(tgt_voxels, fo, &tgt_valid, &tgt_desc, &tgt_normals);
      }
    } catch (const std::exception& e) {
      return fail(std::string("FPFH failed: ") + e.what());
    }
  }

  if (!source_features_) {
    const auto usable = [](const std::vector<char>& v) { return std::count(v.begin(), v.end(), 1); };
    const long src_ok = usable(src_valid), tgt_ok = usable(tgt_valid);
    if (src_ok < 3 || tgt_ok < 3 || src_ok * 10 < static_cast<long>(src_valid.size()) ||
        tgt_ok * 10 < static_cast<long>(tgt_valid.size()))
      return fail("only " + std::to_string(src_ok) + " of " + std::to_string(src_valid.size()) + " source and " +
                  std::to_string(tgt_ok) + " of " + std::to_string(tgt_valid.size()) +
                  " target voxels have an FPFH descriptor: FPFH needs neighbours within " +
                  std::to_string(P.normal_radius_factor * voxel) + " m (normals) and " +
                  std::to_string(P.feature_radius_factor * voxel) +
                  " m (histograms), so the voxel size is probably far below the point spacing");
  }

  // 3. Putative correspondences.
  fe::FeatureMatches matches;
  {
    ScopedStageTimer t(result_.timings, "matching");
    try {
      matches = fe::matchFeatures(src_desc, tgt_desc, &src_valid, &tgt_valid, P.frontEndOptions().matching());
    } catch (const std::exception& e) {
      return fail(std::string("feature matching failed: ") + e.what());
    }
  }
  if (matches.size() < 3)
    return fail("fewer than 3 putative correspondences (" + std::to_string(matches.size()) +
                "): the descriptors are invalid or the clouds too small");

  const Eigen::Matrix3Xd src_pts = dgr_detail::gatherPoints(*src_voxels, matches.source);
  const Eigen::Matrix3Xd tgt_pts = dgr_detail::gatherPoints(*tgt_voxels, matches.target);

  // 4. Weights. A learned stage sees integer voxel coordinates: on clouds spanning far more or
  // far fewer voxels than its training clouds did, it sees shapes it never saw, its weights are
  // not used, and the safeguard decides.
  std::vector<float> weights;
  result_.weighting = weighting_ ? weighting_->name() : "none";
  std::string weighting_note;
  bool use_weighting = static_cast<bool>(weighting_);
  // Measured on the voxels the network sees, not on the input points: a LiDAR scan's points crowd
  // near the sensor, so their median radius is half that of its voxels (and of a voxelised copy).
  result_.voxels_across =
      std::min(fe::measureCloudScale(*src_voxels).size, fe::measureCloudScale(*tgt_voxels).size) / voxel;
  if (weighting_ && weighting_->trainedVoxelSize() > 0.0 &&
      !(result_.voxels_across >= P.network_min_voxels_across && result_.voxels_across <= P.network_max_voxels_across)) {
    std::ostringstream note;
    note << "the network is used on clouds " << P.network_min_voxels_across << "-" << P.network_max_voxels_across
         << " voxels across, not on clouds " << result_.voxels_across << " voxels across (at " << voxel
         << " m): the safeguard decides; ";
    weighting_note = note.str();
    PCL_DEBUG("[pcl::%s::computeTransformation] %s\n", reg_name_.c_str(), weighting_note.c_str());
    result_.weighting += " (not used)";
    use_weighting = false;
  }
  if (coarse_to_fine) {
    std::ostringstream note;
    note << "the pose was found at the " << voxel << " m voxels read off the clouds and refined by ICP down to "
         << fine_voxel << " m (coarse_to_fine); ";
    weighting_note = note.str();
  }
  if (use_weighting) {
    ScopedStageTimer t(result_.timings, "weighting");
    try {
      if (!weighting_->computeWeights(src_pts, tgt_pts, voxel, weights))
        weights.clear();
    } catch (const std::exception& e) {
      return fail("the weighting stage '" + weighting_->name() + "' failed: " + e.what());
    }
  }

  // 5. DGR path or safeguard.
  const Eigen::Matrix3Xd src_all = dgr_detail::gatherAll(*src_voxels);
  const Eigen::Matrix3Xd tgt_all = dgr_detail::gatherAll(*tgt_voxels);
  const pcl_dgr::core::DgrSolverOptions solver_options = P.solverOptions();
  pcl_dgr::core::SafeguardFunction safeguard;
  // The safeguard's pool when it draws among the k nearest descriptors (correspondence randomness).
  Eigen::Matrix3Xd pool_src, pool_tgt;
  std::vector<float> pool_weights;
  if (P.safeguard_method == pcl_dgr::SafeguardMethod::Prerejective) {
    if constexpr (std::is_same_v<PointSource, PointTarget>) {
      safeguard = [&](const Eigen::Matrix3Xd&, const Eigen::Matrix3Xd&) {
        pcl_dgr::core::SafeguardOutcome out;
        out.method = "prerejective";
        // Prerejective re-matches descriptors itself; NaN descriptors must not reach its k-d tree.
        auto select = [](const PointCloudSource& pts, const FeatureCloud& feats, const std::vector<char>& ok,
                         PointCloudSource& out_pts, FeatureCloud& out_feats) {
          for (std::size_t i = 0; i < pts.size(); ++i)
            if (ok[i]) {
              out_pts.push_back(pts[i]);
              out_feats.push_back(feats[i]);
            }
        };
        auto s = pcl::make_shared<PointCloudSource>();
        auto t = pcl::make_shared<PointCloudSource>();
        auto sf = pcl::make_shared<FeatureCloud>();
        auto tf = pcl::make_shared<FeatureCloud>();
        select(*src_voxels, *src_features, src_valid, *s, *sf);
        select(*tgt_voxels, *tgt_features, tgt_valid, *t, *tf);
        pcl::SampleConsensusPrerejective<PointSource, PointSource, FeatureT> sac;
        sac.setInputSource(s);
        sac.setSourceFeatures(sf);
        sac.setInputTarget(t);
        sac.setTargetFeatures(tf);
        sac.setMaximumIterations(P.ransac_max_hypotheses);
        sac.setNumberOfSamples(P.ransac_sample_size);
        sac.setCorrespondenceRandomness(P.correspondence_randomness);
        sac.setSimilarityThreshold(static_cast<float>(P.ransac_edge_length_similarity));
        sac.setMaxCorrespondenceDistance(P.inlierThreshold(voxel));
        sac.setInlierFraction(static_cast<float>(P.inlier_fraction));
        // SampleConsensusPrerejective draws from the process-wide rand(); reseeding it would change
        // the caller's random state, so this option is not deterministic per seed (docs/design_decisions.md).
        PointCloudSource aligned;
        sac.align(aligned);
        out.ok = sac.hasConverged();
        out.hypotheses = P.ransac_max_hypotheses;
        out.transform = pcl_dgr::core::RigidTransform::fromMatrix(sac.getFinalTransformation().template cast<double>());
        out.num_inliers = static_cast<int>(sac.getInliers().size());
        out.fitness = s->empty() ? 0.0 : static_cast<double>(out.num_inliers) / s->size();
        if (!out.ok)
          out.message = "SampleConsensusPrerejective did not converge";
        return out;
      };
    } else {
      return fail("the prerejective safeguard needs the same point type for source and target "
                  "(PCL 1.13's SampleConsensusPrerejective)");
    }
  } else if (P.correspondence_randomness > 1) {
    fe::FeatureMatches pool;
    {
      ScopedStageTimer t(result_.timings, "matching_k_nearest");
      try {
        pool = fe::matchFeaturesKNearest(src_desc, tgt_desc, P.correspondence_randomness, &src_valid, &tgt_valid);
      } catch (const std::exception& e) {
        return fail(std::string("feature matching failed: ") + e.what());
      }
    }
    pool_src = dgr_detail::gatherPoints(*src_voxels, pool.source);
    pool_tgt = dgr_detail::gatherPoints(*tgt_voxels, pool.target);
    // The network weighs each source point's nearest match; the other k - 1 are drawn by the
    // safeguard's uniform share only.
    if (!weights.empty() && solver_options.guided_safeguard) {
      std::vector<float> nearest_weight(src_voxels->size(), 0.0f);
      std::vector<int> nearest_target(src_voxels->size(), -1);
      for (std::size_t k = 0; k < matches.size(); ++k) {
        const float w = weights[k];
        nearest_weight[static_cast<std::size_t>(matches.source[k])] =
            w >= solver_options.policy.weight_threshold ? w : 0.0f;
        nearest_target[static_cast<std::size_t>(matches.source[k])] = matches.target[k];
      }
      pool_weights.resize(pool.size(), 0.0f);
      for (std::size_t k = 0; k < pool.size(); ++k)
        if (nearest_target[static_cast<std::size_t>(pool.source[k])] == pool.target[k])
          pool_weights[k] = nearest_weight[static_cast<std::size_t>(pool.source[k])];
    }
    pcl_dgr::core::CandidatePoolOptions pool_options;
    pool_options.ransac = solver_options.ransac;
    pool_options.restarts = P.safeguard_restarts;
    pool_options.landing_threshold = P.inlierThreshold(voxel);
    pool_options.icp.max_correspondence_distance = P.icp_distance_factor * voxel;
    pool_options.icp.max_iterations = P.use_icp ? P.icp_max_iterations : 0;
    safeguard = [&, pool_options](const Eigen::Matrix3Xd&, const Eigen::Matrix3Xd&) {
      return pcl_dgr::core::candidatePoolSafeguard(pool_src, pool_tgt, pool_weights.empty() ? nullptr : &pool_weights,
                                                   src_all, tgt_all, pool_options);
    };
  }
  const pcl_dgr::core::DgrSolution solution =
      pcl_dgr::core::solveDgr(src_pts, tgt_pts, weights, solver_options, safeguard);
  result_.timings.append(solution.timings);
  result_.weights = solution.weights;
  result_.weight_sum = solution.weight_sum;
  result_.num_valid_weights = solution.num_valid;
  result_.refinement_iterations = solution.refinement.iterations;
  const bool safeguard_ran = solution.path == RegistrationPath::Safeguard || !solution.safeguard.method.empty();
  if (safeguard_ran) {
    result_.safeguard_method = solution.safeguard.method;
    result_.safeguard_inliers = solution.safeguard.num_inliers;
  }
  nr_iterations_ = safeguard_ran ? solution.safeguard.hypotheses : solution.refinement.iterations;
  result_.correspondences.resize(matches.size());
  for (std::size_t k = 0; k < matches.size(); ++k) {
    auto& c = result_.correspondences[k];
    c.index_query = src_input[static_cast<std::size_t>(matches.source[k])];
    c.index_match = tgt_keep[static_cast<std::size_t>(matches.target[k])];
    c.weight = solution.weights.empty() ? 0.0f : solution.weights[k];
  }
  // As in SampleConsensusPrerejective, a guess other than the identity is a hypothesis of its own.
  const bool guess_competes = !guess.isApprox(Matrix4::Identity(), 0.01f);
  if (!solution.converged && !guess_competes)
    return fail("no pose: " + solution.message);

  Eigen::Matrix4d T = solution.transform.matrix();
  if (solution.converged) {
    // 6. Optional ICP on the downsampled clouds.
    if (P.use_icp && P.icp_max_iterations > 0) {
      ScopedStageTimer t(result_.timings, "icp");
      pcl_dgr::core::IcpOptions io;
      io.max_correspondence_distance = P.icp_distance_factor * voxel;
      io.max_iterations = P.icp_max_iterations;
      const pcl_dgr::core::IcpResult icp =
          pcl_dgr::core::pointToPointIcp(src_all, tgt_all, pcl_dgr::core::RigidTransform::fromMatrix(T), io);
      result_.icp_converged = icp.ok;
      result_.icp_iterations = icp.iterations;
      if (icp.ok)
        T = icp.transform.matrix();
    }

    // 6b. Coarse to fine: ICP on the working voxels, the voxel halved from level to level (a pose
    // right to a coarse voxel is too far off for 2 x a fine voxel in one step).
    if (coarse_to_fine) {
      pcl::Indices src_fine, tgt_fine;
      {
        ScopedStageTimer t(result_.timings, "voxelize_fine");
        src_fine = fe::voxelDownsampleIndices(*source_points, fine_voxel);
        tgt_fine = fe::voxelDownsampleIndices(*target_, fine_voxel);
      }
      result_.num_source_points = src_fine.size();
      result_.num_target_points = tgt_fine.size();
      ScopedStageTimer t(result_.timings, "icp_fine");
      for (const double level : dgr_detail::fineIcpLevels(voxel, fine_voxel)) {
        const bool last = level == fine_voxel;
        const PointCloudSource src_level(*source_points,
                                         last ? src_fine : fe::voxelDownsampleIndices(*source_points, level));
        const PointCloudTarget tgt_level(*target_, last ? tgt_fine : fe::voxelDownsampleIndices(*target_, level));
        pcl_dgr::core::IcpOptions io;
        io.max_correspondence_distance = P.icp_distance_factor * level;
        io.max_iterations = P.icp_max_iterations;
        io.min_point_motion = P.fine_icp_min_motion_factor * level;
        const pcl_dgr::core::IcpResult icp =
            pcl_dgr::core::pointToPointIcp(dgr_detail::gatherAll(src_level), dgr_detail::gatherAll(tgt_level),
                                           pcl_dgr::core::RigidTransform::fromMatrix(T), io);
        result_.icp_iterations += icp.iterations;
        result_.icp_converged = result_.icp_converged && icp.ok;
        if (!icp.ok)
          break;
        T = icp.transform.matrix();
      }
    }
  }

  // 7. Inliers as PCL counts them (source points with a target point within the inlier threshold),
  // for the guess's competition and the inlier fraction; confidence at the global stage's voxels
  // (where the confidence model was calibrated).
  ScopedStageTimer evaluate_timer(result_.timings, "evaluate");
  inlier_query_.source = input_;
  inlier_query_.target = target_;
  inlier_query_.use_subset = subset != nullptr;
  inlier_query_.subset = subset ? *subset : pcl::Indices{};
  inlier_query_.threshold = P.inlierThreshold(fine_voxel);
  bool from_guess = !solution.converged;
  if (from_guess)
    T = guess.template cast<double>();
  inlier_query_.pose = T;
  inliers_ready_ = false;
  if (guess_competes || P.inlier_fraction > 0.0) {
    std::vector<Eigen::Matrix4d> poses{T};
    if (guess_competes && !from_guess)
      poses.push_back(guess.template cast<double>());
    std::vector<pcl::Indices> counted = countInliers(inlier_query_, poses);
    const bool guess_wins = counted.size() == 2 && counted[1].size() > counted[0].size();
    if (guess_wins) {
      T = poses[1];
      inlier_query_.pose = T;
      from_guess = true;
    }
    inliers_ = std::move(counted[guess_wins ? 1 : 0]);
    inliers_ready_ = true;
  }
  const std::size_t num_source = subset ? subset->size() : input_->size();
  const double thr = P.ransac_threshold_factor * voxel;
  const pcl_dgr::core::RigidTransform final_pose = pcl_dgr::core::RigidTransform::fromMatrix(T);
  Eigen::Matrix3Xd corr_src(3, static_cast<Eigen::Index>(matches.size())), corr_tgt(3, corr_src.cols());
  int support = 0; // correspondences within the threshold under the final pose
  for (std::size_t k = 0; k < matches.size(); ++k) {
    const auto col = static_cast<Eigen::Index>(k);
    corr_src.col(col) = src_all.col(matches.source[k]);
    corr_tgt.col(col) = tgt_all.col(matches.target[k]);
    support += (final_pose.apply(corr_src.col(col)) - corr_tgt.col(col)).squaredNorm() < thr * thr;
  }
  result_.support_inliers = support;
  result_.confidence_features =
      pcl_dgr::core::measureConfidenceFeatures(src_all, tgt_all, tgt_normals, corr_src, corr_tgt, solution.weights,
                                               final_pose, thr, solution.path == RegistrationPath::Safeguard);
  result_.inlier_ratio = result_.confidence_features.inlier_ratio;
  result_.fitness = result_.confidence_features.fitness;
  result_.confidence = P.confidence_model.predict(result_.confidence_features);
  evaluate_timer.stop();

  // A pose is reported as converged only when the run's own evidence says it is likely right; a
  // weaker one is still returned (getFinalTransformation(), getResult()) but not as converged.
  final_transformation_ = T.cast<float>();
  transformation_ = final_transformation_;
  // The caller's acceptance rule when they gave one (SampleConsensusPrerejective's inlier
  // fraction), else the calibrated confidence; either way a pose needs support and a determined
  // geometry.
  const bool caller_rule = P.inlier_fraction > 0.0;
  const bool confident = result_.confidence >= P.min_confidence;
  const std::size_t global_voxels = std::min(src_keep.size(), tgt_keep.size());
  const bool enough_voxels = global_voxels >= static_cast<std::size_t>(P.min_support_voxels);
  const bool supported = support >= P.min_support_inliers && enough_voxels;
  const bool degenerate = result_.confidence_features.constraint < P.confidence_model.degenerate_constraint;
  const bool enough_inliers =
      static_cast<double>(inliers_.size()) >= P.inlier_fraction * static_cast<double>(num_source);
  converged_ = supported && !degenerate && (caller_rule ? enough_inliers : confident);
  result_.converged = converged_;
  result_.path = from_guess ? RegistrationPath::Guess : solution.path;
  result_.transformation = T;
  result_.message =
      weighting_note + (from_guess ? std::string(solution.converged ? "the initial guess has more inliers than "
                                                                      "the estimated pose: guess kept"
                                                                    : "no pose estimated (" + solution.message +
                                                                          "): the initial guess evaluated")
                                   : solution.message);
  if (!converged_) {
    std::ostringstream why;
    if (degenerate)
      why << "; degenerate geometry: the overlap leaves the pose free along some direction";
    if (!enough_voxels)
      why << "; the pose was found on " << src_keep.size() << " source and " << tgt_keep.size() << " target voxels of "
          << voxel << " m, fewer than min_support_voxels " << P.min_support_voxels
          << ": the clouds are too small for this voxel size (a smaller one, or 0 to read it off the clouds)";
    else if (!supported)
      why << "; only " << support << " correspondences (of " << matches.size() << ", on " << src_keep.size()
          << " source voxels) agree with the pose, below min_support_inliers " << P.min_support_inliers
          << ": too little support to trust it";
    if (caller_rule && !enough_inliers)
      why << "; " << inliers_.size() << " of " << num_source << " source points within " << inlier_query_.threshold
          << " m of the target, below the inlier fraction " << P.inlier_fraction;
    if (!caller_rule && !confident)
      why << "; confidence " << result_.confidence << " below min_confidence " << P.min_confidence << " (inlier ratio "
          << result_.inlier_ratio << ", overlap " << result_.fitness << ", constraint "
          << result_.confidence_features.constraint << ")";
    why << ": pose not trusted";
    result_.message += why.str();
    PCL_WARN("[pcl::%s::computeTransformation] %s\n", reg_name_.c_str(), result_.message.c_str());
  } else {
    dgr_detail::transformCloud(output, output, final_transformation_);
  }
}

#undef PCL_DGR_CLASS
#undef PCL_DGR_TPL

} // namespace pcl
