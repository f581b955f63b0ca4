#pragma once

#include <pcl_dgr/core/point_to_point_icp.h>
#include <pcl_dgr/core/radius_grid.h>
#include <pcl_dgr/frontend/front_end.h>
#include <pcl_dgr/registration/default_weighting.h>
#include <pcl_dgr/registration/dgr_registration.h>

#include <pcl/common/transforms.h>
#include <pcl/console/print.h>
#include <pcl/registration/sample_consensus_prerejective.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <mutex>
#include <sstream>
#include <type_traits>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl {

namespace dgr_detail {

/// Sets the OpenMP thread count for a scope and restores it afterwards.
class ScopedOmpThreads {
public:
  explicit ScopedOmpThreads(int threads)
  {
#ifdef _OPENMP
    saved_ = omp_get_max_threads();
    if (threads > 0)
      omp_set_num_threads(threads);
#else
    (void)threads;
#endif
  }
  ~ScopedOmpThreads()
  {
#ifdef _OPENMP
    omp_set_num_threads(saved_);
#endif
  }

private:
  int saved_ = 1;
};

/// The target search tree pcl::Registration::initCompute() builds on every align(): DGR never
/// searches it, so the k-d tree is built only if someone does (getFitnessScore()).
template <typename PointT>
class LazyKdTree : public pcl::search::KdTree<PointT> {
public:
  using Base = pcl::search::KdTree<PointT>;
  using typename Base::IndicesConstPtr;
  using typename Base::PointCloudConstPtr;
  using Base::nearestKSearch;
  using Base::radiusSearch;

  void setInputCloud(const PointCloudConstPtr& cloud, const IndicesConstPtr& indices = IndicesConstPtr()) override
  {
    std::lock_guard<std::mutex> lock(mutex_);
    this->input_ = cloud;
    this->indices_ = indices;
    built_ = false;
  }
  int nearestKSearch(const PointT& point, int k, pcl::Indices& k_indices, std::vector<float>& k_sqr_distances) const override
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
Eigen::Matrix3Xd gatherPoints(const pcl::PointCloud<PointT>& cloud, const std::vector<int>& indices,
                              const Eigen::Matrix4d& transform)
{
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(indices.size()));
  const Eigen::Matrix3d R = transform.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = transform.topRightCorner<3, 1>();
  for (std::size_t k = 0; k < indices.size(); ++k)
    m.col(static_cast<Eigen::Index>(k)) = R * cloud[indices[k]].getVector3fMap().template cast<double>() + t;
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

template <typename PointT>
void transformCloud(const pcl::PointCloud<PointT>& in, pcl::PointCloud<PointT>& out, const Eigen::Matrix4f& T)
{
  if constexpr (pcl::traits::has_normal_v<PointT>)
    pcl::transformPointCloudWithNormals(in, out, T);
  else
    pcl::transformPointCloud(in, out, T);
}

} // namespace dgr_detail

template <typename PointT, typename FeatureT>
DGRRegistration<PointT, FeatureT>::DGRRegistration() : DGRRegistration(pcl_dgr::DGRParameters::indoor())
{
}

template <typename PointT, typename FeatureT>
DGRRegistration<PointT, FeatureT>::DGRRegistration(const pcl_dgr::DGRParameters& parameters)
    : parameters_(parameters), weighting_(pcl_dgr::defaultWeighting())
{
  reg_name_ = "DGRRegistration";
  this->setSearchMethodTarget(pcl::make_shared<dgr_detail::LazyKdTree<PointT>>());
}

template <typename PointT, typename FeatureT>
void DGRRegistration<PointT, FeatureT>::setInputSource(const PointCloudSourceConstPtr& cloud)
{
  this->source_cloud_updated_ = true;
  pcl::PCLBase<PointT>::setInputCloud(cloud);
}

template <typename PointT, typename FeatureT>
void DGRRegistration<PointT, FeatureT>::setInputTarget(const PointCloudTargetConstPtr& cloud)
{
  target_ = cloud;
  this->target_cloud_updated_ = true;
}

template <typename PointT, typename FeatureT>
void DGRRegistration<PointT, FeatureT>::fail(const std::string& message)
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

template <typename PointT, typename FeatureT>
double DGRRegistration<PointT, FeatureT>::coarseVoxelSize() const
{
  const pcl_dgr::DGRParameters& P = parameters_;
  if (!P.coarse_to_fine || !P.downsample || !P.use_icp || P.icp_max_iterations <= 0 || !weighting_)
    return 0.0;
  const double trained = weighting_->trainedVoxelSize();
  return trained > 0.0 && P.voxel_size * P.max_voxel_ratio < trained ? trained : 0.0;
}

template <typename PointT, typename FeatureT>
void DGRRegistration<PointT, FeatureT>::computeTransformation(PointCloudSource& output, const Matrix4& guess)
{
  using pcl_dgr::core::RegistrationPath;
  using pcl_dgr::core::ScopedStageTimer;
  namespace fe = pcl_dgr::frontend;

  result_ = pcl_dgr::DGRResult{};
  inliers_.clear();
  ScopedStageTimer total_timer(result_.timings, "total");
  const dgr_detail::ScopedOmpThreads threads(parameters_.num_threads);
  const double fine_voxel = parameters_.voxel_size; // the caller's: the final ICP runs at it

  if (const std::string problem = parameters_.validate(); !problem.empty())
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

  // Coordinates must fit the integer voxel grid (and the network's 6D grid) at this voxel size.
  {
    double extent = 0.0;
    double side[2] = {0.0, 0.0}; // largest side of each cloud's bounding box
    int c = 0;
    for (const auto* cloud : {&*input_, &*target_}) {
      Eigen::Array3d lo = Eigen::Array3d::Constant(std::numeric_limits<double>::max()), hi = -lo;
      for (const auto& p : cloud->points)
        if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) {
          const Eigen::Array3d q(p.x, p.y, p.z);
          lo = lo.min(q);
          hi = hi.max(q);
          extent = std::max(extent, q.abs().maxCoeff());
        }
      side[c++] = (hi >= lo).all() ? (hi - lo).maxCoeff() : 0.0;
    }
    if (extent / fine_voxel > pcl_dgr::frontend::kMaxVoxelIndex) {
      std::ostringstream reason;
      reason << "coordinates up to " << extent << " m at a voxel size of " << fine_voxel
             << " m exceed the voxel grid (at most " << pcl_dgr::frontend::kMaxVoxelIndex
             << " voxels from the origin): move the clouds nearer the origin or use a larger voxel size";
      return fail(reason.str());
    }
    // A cloud without two distinct finite points is reported after voxelisation, with the counts.
    if (std::min(side[0], side[1]) > 0.0 && std::min(side[0], side[1]) < 2.0 * fine_voxel) {
      std::ostringstream reason;
      reason << "the voxel size " << fine_voxel << " m is too large for the clouds (source " << side[0] << " m, target "
             << side[1] << " m across): each needs several voxels across; use a smaller voxel size";
      return fail(reason.str());
    }
  }

  // 1. Voxel downsampling (first point per voxel, as the reference), at the voxel size where the
  // pose is found: the caller's, or for fine voxels the learned weighting's own (coarse to fine).
  pcl_dgr::DGRParameters P = parameters_; // the global stage's parameters
  pcl::Indices src_keep, tgt_keep;
  {
    ScopedStageTimer t(result_.timings, "voxelize");
    if (const double coarse = coarseVoxelSize(); coarse > 0.0) {
      src_keep = fe::voxelDownsampleIndices(*input_, coarse);
      tgt_keep = fe::voxelDownsampleIndices(*target_, coarse);
      if (std::min(src_keep.size(), tgt_keep.size()) >= static_cast<std::size_t>(P.coarse_min_points))
        P.voxel_size = coarse;
    }
    if (P.voxel_size == fine_voxel) {
      if (P.downsample) {
        src_keep = fe::voxelDownsampleIndices(*input_, fine_voxel);
        tgt_keep = fe::voxelDownsampleIndices(*target_, fine_voxel);
      } else {
        src_keep = fe::finiteIndices(*input_);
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
  auto src_voxels = pcl::make_shared<pcl::PointCloud<PointT>>(*input_, src_keep);
  auto tgt_voxels = pcl::make_shared<pcl::PointCloud<PointT>>(*target_, tgt_keep);

  // 2. Descriptors: the user's (one per input point), or FPFH on the voxels, whose normals are
  // oriented by a rule that does not depend on the frame unless the parameters say otherwise.
  typename FeatureCloud::Ptr src_features, tgt_features;
  std::vector<char> src_valid, tgt_valid;
  std::vector<Eigen::Vector3f> tgt_normals; // for the confidence: how well the overlap constrains the pose
  fe::FeatureMatrix src_desc, tgt_desc;
  if (source_features_) {
    src_features = pcl::make_shared<FeatureCloud>(*source_features_, src_keep);
    tgt_features = pcl::make_shared<FeatureCloud>(*target_features_, tgt_keep);
    try {
      src_desc = fe::toFeatureMatrix(*src_features, &src_valid);
      tgt_desc = fe::toFeatureMatrix(*tgt_features, &tgt_valid);
      ScopedStageTimer t(result_.timings, "normals"); // FPFH computes them on the way otherwise
      tgt_normals = fe::voxelNormals<PointT>(*tgt_voxels, P.normal_radius_factor * voxel);
    } catch (const std::exception& e) {
      return fail(e.what());
    }
  } else if constexpr (std::is_same_v<FeatureT, pcl::FPFHSignature33>) {
    const fe::FpfhOptions fo = P.frontEndOptions().fpfh();
    try {
      {
        ScopedStageTimer t(result_.timings, "features_source");
        src_features = fe::computeFpfh<PointT>(src_voxels, fo, &src_valid, &src_desc);
      }
      {
        ScopedStageTimer t(result_.timings, "features_target");
        tgt_features = fe::computeFpfh<PointT>(tgt_voxels, fo, &tgt_valid, &tgt_desc, &tgt_normals);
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

  const Eigen::Matrix4d guess_d = guess.template cast<double>();
  const Eigen::Matrix3Xd src_pts = dgr_detail::gatherPoints(*src_voxels, matches.source, guess_d);
  const Eigen::Matrix3Xd tgt_pts = dgr_detail::gatherPoints(*tgt_voxels, matches.target, Eigen::Matrix4d::Identity());

  // 4. Weights. A learned stage far from its training voxel size sees coordinates it never saw:
  // its weights are not used, and the safeguard decides.
  std::vector<float> weights;
  result_.weighting = weighting_ ? weighting_->name() : "none";
  std::string weighting_note;
  bool use_weighting = static_cast<bool>(weighting_);
  if (weighting_ && weighting_->trainedVoxelSize() > 0.0) {
    const double ratio = voxel / weighting_->trainedVoxelSize();
    if (ratio > P.max_voxel_ratio || ratio < 1.0 / P.max_voxel_ratio) {
      std::ostringstream note;
      note << "the network was trained at " << weighting_->trainedVoxelSize() << " m voxels and is not used at " << voxel
           << " m (max_voxel_ratio " << P.max_voxel_ratio << "): the safeguard decides; ";
      weighting_note = note.str();
      PCL_WARN("[pcl::%s::computeTransformation] %s\n", reg_name_.c_str(), weighting_note.c_str());
      result_.weighting += " (not used)";
      use_weighting = false;
    }
  }
  if (coarse_to_fine) {
    std::ostringstream note;
    note << "the pose was found at the network's " << voxel << " m voxels and refined by ICP down to " << fine_voxel
         << " m (coarse_to_fine); ";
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
  pcl_dgr::core::SafeguardFunction safeguard;
  if (P.safeguard_method == pcl_dgr::SafeguardMethod::Prerejective) {
    safeguard = [&](const Eigen::Matrix3Xd&, const Eigen::Matrix3Xd&) {
      pcl_dgr::core::SafeguardOutcome out;
      out.method = "prerejective";
      // Prerejective re-matches descriptors itself; NaN descriptors must not reach its k-d tree.
      auto select = [](const pcl::PointCloud<PointT>& pts, const FeatureCloud& feats, const std::vector<char>& ok,
                       const Eigen::Matrix4d& T, pcl::PointCloud<PointT>& out_pts, FeatureCloud& out_feats) {
        const Eigen::Matrix3f R = T.topLeftCorner<3, 3>().cast<float>();
        const Eigen::Vector3f tr = T.topRightCorner<3, 1>().cast<float>();
        for (std::size_t i = 0; i < pts.size(); ++i)
          if (ok[i]) {
            PointT p = pts[i];
            p.getVector3fMap() = R * pts[i].getVector3fMap() + tr;
            out_pts.push_back(p);
            out_feats.push_back(feats[i]);
          }
      };
      auto s = pcl::make_shared<pcl::PointCloud<PointT>>();
      auto t = pcl::make_shared<pcl::PointCloud<PointT>>();
      auto sf = pcl::make_shared<FeatureCloud>();
      auto tf = pcl::make_shared<FeatureCloud>();
      select(*src_voxels, *src_features, src_valid, guess_d, *s, *sf);
      select(*tgt_voxels, *tgt_features, tgt_valid, Eigen::Matrix4d::Identity(), *t, *tf);
      pcl::SampleConsensusPrerejective<PointT, PointT, FeatureT> sac;
      sac.setInputSource(s);
      sac.setSourceFeatures(sf);
      sac.setInputTarget(t);
      sac.setTargetFeatures(tf);
      sac.setMaximumIterations(P.prerejective_iterations);
      sac.setNumberOfSamples(P.prerejective_samples);
      sac.setCorrespondenceRandomness(P.prerejective_correspondence_randomness);
      sac.setSimilarityThreshold(P.prerejective_similarity);
      sac.setMaxCorrespondenceDistance(P.prerejective_distance_factor * voxel);
      sac.setInlierFraction(P.prerejective_inlier_fraction);
      // SampleConsensusPrerejective draws from the process-wide rand(); reseeding it would change
      // the caller's random state, so this option is not deterministic per seed (README).
      pcl::PointCloud<PointT> aligned;
      sac.align(aligned);
      out.ok = sac.hasConverged();
      out.transform = pcl_dgr::core::RigidTransform::fromMatrix(sac.getFinalTransformation().template cast<double>());
      out.num_inliers = static_cast<int>(sac.getInliers().size());
      out.fitness = s->empty() ? 0.0 : static_cast<double>(out.num_inliers) / s->size();
      if (!out.ok)
        out.message = "SampleConsensusPrerejective did not converge";
      return out;
    };
  }
  const pcl_dgr::core::DgrSolution solution = pcl_dgr::core::solveDgr(src_pts, tgt_pts, weights, P.solverOptions(), safeguard);
  result_.timings.append(solution.timings);
  result_.weights = solution.weights;
  result_.weight_sum = solution.weight_sum;
  result_.num_valid_weights = solution.num_valid;
  result_.refinement_iterations = solution.refinement.iterations;
  if (solution.path == RegistrationPath::Safeguard || !solution.safeguard.method.empty()) {
    result_.safeguard_method = solution.safeguard.method;
    result_.safeguard_inliers = solution.safeguard.num_inliers;
  }
  result_.correspondences.resize(matches.size());
  for (std::size_t k = 0; k < matches.size(); ++k) {
    auto& c = result_.correspondences[k];
    c.index_query = src_keep[static_cast<std::size_t>(matches.source[k])];
    c.index_match = tgt_keep[static_cast<std::size_t>(matches.target[k])];
    c.weight = solution.weights.empty() ? 0.0f : solution.weights[k];
  }
  if (!solution.converged) {
    fail("no pose: " + solution.message);
    return;
  }

  Eigen::Matrix4d T = solution.transform.matrix() * guess_d;

  // 6. Optional ICP on the downsampled clouds (from the original source frame).
  const Eigen::Matrix3Xd src_all = dgr_detail::gatherAll(*src_voxels);
  const Eigen::Matrix3Xd tgt_all = dgr_detail::gatherAll(*tgt_voxels);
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

  // 6b. Coarse to fine: ICP on the caller's voxels, the voxel halved from level to level (a pose
  // right to a coarse voxel is too far off for 2 x a fine voxel in one step).
  if (coarse_to_fine) {
    pcl::Indices src_fine, tgt_fine;
    {
      ScopedStageTimer t(result_.timings, "voxelize_fine");
      src_fine = fe::voxelDownsampleIndices(*input_, fine_voxel);
      tgt_fine = fe::voxelDownsampleIndices(*target_, fine_voxel);
    }
    result_.num_source_points = src_fine.size();
    result_.num_target_points = tgt_fine.size();
    ScopedStageTimer t(result_.timings, "icp_fine");
    for (const double level : dgr_detail::fineIcpLevels(voxel, fine_voxel)) {
      const bool last = level == fine_voxel;
      const pcl::PointCloud<PointT> src_level(*input_, last ? src_fine : fe::voxelDownsampleIndices(*input_, level));
      const pcl::PointCloud<PointT> tgt_level(*target_, last ? tgt_fine : fe::voxelDownsampleIndices(*target_, level));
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

  // Fitness, inliers and confidence under the final pose, measured at the global stage's voxels
  // (the confidence model was calibrated there).
  {
    ScopedStageTimer t(result_.timings, "evaluate");
    const double thr = P.ransac_threshold_factor * voxel;
    const pcl_dgr::core::RigidTransform final_pose = pcl_dgr::core::RigidTransform::fromMatrix(T);
    Eigen::Matrix3Xd corr_src(3, static_cast<Eigen::Index>(matches.size())), corr_tgt(3, corr_src.cols());
    for (std::size_t k = 0; k < matches.size(); ++k) {
      corr_src.col(static_cast<Eigen::Index>(k)) = src_all.col(matches.source[k]);
      corr_tgt.col(static_cast<Eigen::Index>(k)) = tgt_all.col(matches.target[k]);
      if ((final_pose.apply(corr_src.col(static_cast<Eigen::Index>(k))) - corr_tgt.col(static_cast<Eigen::Index>(k)))
              .squaredNorm() < thr * thr)
        inliers_.push_back(src_keep[static_cast<std::size_t>(matches.source[k])]);
    }
    result_.confidence_features = pcl_dgr::core::measureConfidenceFeatures(
        src_all, tgt_all, tgt_normals, corr_src, corr_tgt, solution.weights, final_pose, thr,
        solution.path == RegistrationPath::Safeguard);
    result_.inlier_ratio = result_.confidence_features.inlier_ratio;
    result_.fitness = result_.confidence_features.fitness;
    result_.confidence = P.confidence_model.predict(result_.confidence_features);
  }

  // A pose is reported as converged only when the run's own evidence says it is likely right; a
  // weaker one is still returned (getFinalTransformation(), getResult()) but not as converged.
  final_transformation_ = T.cast<float>();
  transformation_ = final_transformation_;
  converged_ = result_.confidence >= P.min_confidence;
  result_.converged = converged_;
  result_.path = solution.path;
  result_.transformation = T;
  result_.message = weighting_note + solution.message;
  if (!converged_) {
    std::ostringstream why;
    if (result_.confidence_features.constraint < P.confidence_model.degenerate_constraint)
      why << "; degenerate geometry: the overlap leaves the pose free along some direction";
    why << "; confidence " << result_.confidence << " below min_confidence " << P.min_confidence << " (inlier ratio "
        << result_.inlier_ratio << ", overlap " << result_.fitness << ", constraint "
        << result_.confidence_features.constraint << "): pose not trusted";
    result_.message += why.str();
    PCL_WARN("[pcl::%s::computeTransformation] %s\n", reg_name_.c_str(), result_.message.c_str());
  }
  dgr_detail::transformCloud(*input_, output, final_transformation_);
}

} // namespace pcl


