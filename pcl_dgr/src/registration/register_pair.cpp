#include <pcl_dgr/registration/register_pair.h>

#include <pcl_dgr/core/candidate_pool_safeguard.h>
#include <pcl_dgr/core/compatibility_consensus.h>
#include <pcl_dgr/core/disjoint_consensus_safeguard.h>
#include <pcl_dgr/core/point_to_point_icp.h>
#include <pcl_dgr/core/radius_grid.h>
#include <pcl_dgr/core/registration_confidence.h>
#include <pcl_dgr/core/stage_timer.h>
#include <pcl_dgr/frontend/cloud_scale.h>
#include <pcl_dgr/frontend/dominant_plane.h>
#include <pcl_dgr/frontend/fpfh_features.h>
#include <pcl_dgr/frontend/voxel_downsample.h>
#include <pcl_dgr/frontend/voxel_key.h>
#include <pcl_dgr/omp_threads.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

namespace pcl_dgr {

namespace fe = frontend;
using core::RegistrationPath;
using core::ScopedStageTimer;

namespace {

Eigen::Matrix3Xd gatherPoints(const fe::PointView& cloud, const pcl::Indices& indices)
{
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(indices.size()));
  for (std::size_t k = 0; k < indices.size(); ++k)
    m.col(static_cast<Eigen::Index>(k)) = cloud[static_cast<std::size_t>(indices[k])].cast<double>();
  return m;
}

Eigen::Matrix3Xd gatherAll(const fe::PointView& cloud)
{
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(cloud.size));
  for (std::size_t k = 0; k < cloud.size; ++k)
    m.col(static_cast<Eigen::Index>(k)) = cloud[k].cast<double>();
  return m;
}

Eigen::Matrix3Xd gatherAll(const std::vector<Eigen::Vector3f>& points) { return gatherAll(fe::viewOf(points)); }

/// The finite points of `cloud` among `indices` (all when null), as columns, with their indices.
Eigen::Matrix3Xd gatherFinite(const fe::PointView& cloud, const pcl::Indices* indices, pcl::Indices& kept)
{
  kept.clear();
  const std::size_t n = indices ? indices->size() : cloud.size;
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = indices ? (*indices)[k] : static_cast<pcl::index_t>(k);
    if (cloud.isFinite(static_cast<std::size_t>(i)))
      kept.push_back(i);
  }
  return gatherPoints(cloud, kept);
}

/// Largest |coordinate| and largest bounding-box side of a cloud's finite points.
std::pair<double, double> extentAndSide(const fe::PointView& cloud)
{
  double extent = 0.0;
  Eigen::Array3d lo = Eigen::Array3d::Constant(std::numeric_limits<double>::max()), hi = -lo;
  for (std::size_t i = 0; i < cloud.size; ++i)
    if (cloud.isFinite(i)) {
      const Eigen::Array3d q = cloud[i].cast<double>().array();
      lo = lo.min(q);
      hi = hi.max(q);
      extent = std::max(extent, q.abs().maxCoeff());
    }
  return {extent, (hi >= lo).all() ? (hi - lo).maxCoeff() : 0.0};
}

/// ICP levels from a coarse voxel to a fine one: coarse / 2, coarse / 4, ... while more than 1.5x
/// the fine voxel, then the fine voxel itself.
std::vector<double> fineIcpLevels(double coarse, double fine)
{
  std::vector<double> levels;
  for (double v = coarse / 2.0; v > 1.5 * fine; v /= 2.0)
    levels.push_back(v);
  levels.push_back(fine);
  return levels;
}

/// The automatic voxel where the pose is found for a finer working voxel (coarse to fine), else 0.
double coarseVoxelSize(const DGRParameters& P, double automatic_voxel, bool has_weighting)
{
  if (!P.front_end.coarse_to_fine || !P.front_end.downsample || !P.icp.enabled || P.icp.max_iterations <= 0 ||
      !has_weighting)
    return 0.0;
  return automatic_voxel > 0.0 && P.voxel_size * P.front_end.max_voxel_ratio < automatic_voxel ? automatic_voxel : 0.0;
}

/// A failure: the identity, not converged, no path, and why.
DGRResult& fail(DGRResult& result, const std::string& message)
{
  result.converged = false;
  result.path = RegistrationPath::None;
  result.transformation.setIdentity();
  result.message = message;
  return result;
}

} // namespace

DescriptorRows descriptorRowsOf(const frontend::FeatureMatrix& descriptors)
{
  return [&descriptors](const pcl::Indices& rows, std::vector<char>& valid) {
    frontend::FeatureMatrix m(static_cast<Eigen::Index>(rows.size()), descriptors.cols());
    valid.assign(rows.size(), 1);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      m.row(static_cast<Eigen::Index>(k)) = descriptors.row(rows[k]);
      valid[k] = m.row(static_cast<Eigen::Index>(k)).allFinite() ? 1 : 0;
    }
    return m;
  };
}

std::vector<pcl::Indices> countPointInliers(const PairCloud& source, const PairCloud& target, double threshold,
                                            const std::vector<Eigen::Matrix4d>& poses)
{
  pcl::Indices target_kept, source_kept;
  const core::RadiusGrid grid(gatherFinite(target.points, nullptr, target_kept), threshold);
  const Eigen::Matrix3Xd pts = gatherFinite(source.points, source.indices, source_kept);
  std::vector<pcl::Indices> inliers;
  for (const Eigen::Matrix4d& pose : poses) {
    const Eigen::Matrix3d R = pose.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = pose.topRightCorner<3, 1>();
    std::vector<char> inlier(source_kept.size(), 0);
#pragma omp parallel for schedule(static)
    for (Eigen::Index k = 0; k < pts.cols(); ++k)
      inlier[static_cast<std::size_t>(k)] = grid.nearest(R * pts.col(k) + t) >= 0;
    pcl::Indices out;
    for (std::size_t k = 0; k < source_kept.size(); ++k)
      if (inlier[k])
        out.push_back(source_kept[k]);
    inliers.push_back(std::move(out));
  }
  return inliers;
}

namespace {

/// FCGF on both clouds. The network's layers on a 5k-voxel cloud gain little from a second thread
/// (27 -> 20 ms per redkitchen cloud), so with two or more threads each cloud gets one of its own,
/// timed together as the stage "features". One thread or many, the descriptors are the same.
void describeBothClouds(const frontend::FcgfNetwork& fcgf, const std::vector<Eigen::Vector3f>& src_voxels,
                        const std::vector<Eigen::Vector3f>& tgt_voxels, double voxel, frontend::FeatureMatrix& src_desc,
                        frontend::FeatureMatrix& tgt_desc, core::StageTimings& timings)
{
#ifdef _OPENMP
  if (omp_get_max_threads() >= 2) {
    ScopedStageTimer t(timings, "features");
    std::exception_ptr failure[2];
#pragma omp parallel num_threads(2)
    {
      const int k = omp_get_thread_num();
      try {
        const ScopedOmpThreads alone(1);
        (k == 0 ? src_desc : tgt_desc) = fcgf.describe(k == 0 ? src_voxels : tgt_voxels, voxel);
      } catch (...) {
        failure[k] = std::current_exception();
      }
    }
    for (const std::exception_ptr& e : failure)
      if (e)
        std::rethrow_exception(e);
    return;
  }
#endif
  {
    ScopedStageTimer t(timings, "features_source");
    src_desc = fcgf.describe(src_voxels, voxel);
  }
  ScopedStageTimer t(timings, "features_target");
  tgt_desc = fcgf.describe(tgt_voxels, voxel);
}

DGRResult& runPipeline(DGRResult& result, const PairCloud& source, const PairCloud& target,
                       const DGRParameters& parameters, const PairContext& context)
{
  DGRParameters P = parameters;
  const ScopedOmpThreads team(P.threads);
  core::InlierWeighting* const weighting = context.weighting;

  if (const std::string problem = P.validate(); !problem.empty())
    return fail(result, "invalid parameters: " + problem);
  if (source.points.empty())
    return fail(result, "the source cloud is empty");
  if (target.points.empty())
    return fail(result, "the target cloud is empty");
  if (!context.guess.allFinite())
    return fail(result, "the initial guess is not finite");
  if (static_cast<bool>(source.descriptors) != static_cast<bool>(target.descriptors))
    return fail(result, "features were given for only one of the two clouds");
  if (target.indices)
    return fail(result, "indices select source points only");
  const pcl::Indices* subset = source.indices;
  std::vector<Eigen::Vector3f> subset_points;
  if (subset) {
    for (const auto i : *subset)
      if (i < 0 || static_cast<std::size_t>(i) >= source.points.size)
        return fail(result, "setIndices() holds index " + std::to_string(i) + ", outside the source cloud of " +
                                std::to_string(source.points.size) + " points");
    if (subset->empty())
      return fail(result, "setIndices() selects no source point");
    subset_points = fe::gather(source.points, subset);
  }
  // The source points that take part; indices into it map back to the caller's through toInput.
  const fe::PointView source_points = subset ? fe::viewOf(subset_points) : source.points;
  const fe::PointView& target_points = target.points;
  const auto toInput = [&](pcl::index_t k) { return subset ? (*subset)[static_cast<std::size_t>(k)] : k; };

  // The scale of the clouds, read off their points: the working voxel when none is given, the
  // voxel a finer one is refined from (coarse_to_fine), and how many voxels the network sees.
  double automatic_voxel = 0.0;
  {
    ScopedStageTimer t(result.timings, "scale");
    const fe::CloudScale source_scale = fe::measureCloudScale(source_points);
    const fe::CloudScale target_scale = fe::measureCloudScale(target_points);
    fe::VoxelChoice choice;
    choice.voxels_across = P.front_end.automatic_voxels_across;
    choice.preferred_voxel = weighting ? weighting->trainedVoxelSize() : 0.0;
    choice.snap_ratio = P.front_end.max_voxel_ratio;
    automatic_voxel = fe::chooseVoxelSize(source_scale, target_scale, choice);
  }
  result.automatic_voxel_size = automatic_voxel;
  if (P.voxel_size == 0.0) {
    if (!(automatic_voxel > 0.0))
      return fail(result, "no voxel size can be read off the clouds (each needs at least 4 distinct finite points): "
                          "set one with setVoxelSize()");
    P.voxel_size = automatic_voxel;
  }
  const double fine_voxel = P.voxel_size; // the working voxel: the final ICP runs at it
  result.voxel_size = fine_voxel;

  // Coordinates must fit the integer voxel grid (and the network's 6D grid) at this voxel size.
  {
    const auto [src_extent, src_side] = extentAndSide(source_points);
    const auto [tgt_extent, tgt_side] = extentAndSide(target_points);
    const double extent = std::max(src_extent, tgt_extent);
    if (extent / fine_voxel > fe::kMaxVoxelIndex) {
      std::ostringstream reason;
      reason << "coordinates up to " << extent << " m at a voxel size of " << fine_voxel
             << " m exceed the voxel grid (at most " << fe::kMaxVoxelIndex
             << " voxels from the origin): move the clouds nearer the origin or use a larger voxel size";
      return fail(result, reason.str());
    }
    // A cloud without two distinct finite points is reported after voxelisation, with the counts.
    if (std::min(src_side, tgt_side) > 0.0 && std::min(src_side, tgt_side) < 2.0 * fine_voxel) {
      std::ostringstream reason;
      reason << "the voxel size " << fine_voxel << " m is too large for the clouds (source " << src_side
             << " m, target " << tgt_side << " m across): each needs several voxels across; use a smaller voxel size";
      return fail(result, reason.str());
    }
  }

  // 1. Voxel downsampling (first point per voxel, as the reference), at the voxel size where the
  // pose is found: the working one, or for fine voxels the learned weighting's own (coarse to fine).
  pcl::Indices src_keep, tgt_keep; // src_keep: into source_points
  {
    ScopedStageTimer t(result.timings, "voxelize");
    if (const double coarse = coarseVoxelSize(P, automatic_voxel, weighting != nullptr); coarse > 0.0) {
      src_keep = fe::voxelDownsampleIndices(source_points, coarse);
      tgt_keep = fe::voxelDownsampleIndices(target_points, coarse);
      if (std::min(src_keep.size(), tgt_keep.size()) >= static_cast<std::size_t>(P.front_end.coarse_min_points))
        P.voxel_size = coarse;
    }
    if (P.voxel_size == fine_voxel) {
      if (P.front_end.downsample) {
        src_keep = fe::voxelDownsampleIndices(source_points, fine_voxel);
        tgt_keep = fe::voxelDownsampleIndices(target_points, fine_voxel);
      } else {
        gatherFinite(source_points, nullptr, src_keep);
        gatherFinite(target_points, nullptr, tgt_keep);
      }
    }
  }
  const double voxel = P.voxel_size;
  const bool coarse_to_fine = voxel != fine_voxel;
  result.global_voxel_size = voxel;
  result.num_source_points = src_keep.size();
  result.num_target_points = tgt_keep.size();
  if (src_keep.size() < 3 || tgt_keep.size() < 3)
    return fail(result, "too few finite points after voxel downsampling (source " + std::to_string(src_keep.size()) +
                            ", target " + std::to_string(tgt_keep.size()) + ", need at least 3 each)");
  pcl::Indices src_input(src_keep.size()); // src_keep as indices into the caller's source
  for (std::size_t k = 0; k < src_keep.size(); ++k)
    src_input[k] = toInput(src_keep[k]);
  const std::vector<Eigen::Vector3f> src_voxels = fe::gather(source.points, &src_input);
  const std::vector<Eigen::Vector3f> tgt_voxels = fe::gather(target_points, &tgt_keep);

  // 2. Descriptors: the caller's (one per input point), or FPFH on the voxels, whose normals are
  // oriented by a rule that does not depend on the frame unless the parameters say otherwise.
  std::vector<char> src_valid, tgt_valid;
  std::vector<Eigen::Vector3f> tgt_normals; // for the confidence: how well the overlap constrains the pose
  fe::FeatureMatrix src_desc, tgt_desc;
  if (source.descriptors) {
    try {
      src_desc = source.descriptors(src_input, src_valid);
      tgt_desc = target.descriptors(tgt_keep, tgt_valid);
      if (static_cast<std::size_t>(src_desc.rows()) != src_input.size() ||
          static_cast<std::size_t>(tgt_desc.rows()) != tgt_keep.size() || src_desc.cols() != tgt_desc.cols() ||
          src_valid.size() != src_input.size() || tgt_valid.size() != tgt_keep.size())
        return fail(result, "the descriptors do not match the points asked for (one row each, of equal length)");
      ScopedStageTimer t(result.timings, "normals"); // FPFH computes them on the way otherwise
      tgt_normals = fe::voxelNormals(tgt_voxels, P.front_end.normal_radius_factor * voxel);
    } catch (const std::exception& e) {
      return fail(result, e.what());
    }
  } else if (P.front_end.descriptor == fe::Descriptor::Fcgf) {
    const fe::FcgfNetwork::Ptr fcgf = context.fcgf ? context.fcgf : fe::FcgfNetwork::embedded();
    if (!fcgf)
      return fail(result, "FCGF descriptors asked for, but this build ships no FCGF model and none was given");
    try {
      describeBothClouds(*fcgf, src_voxels, tgt_voxels, voxel, src_desc, tgt_desc, result.timings);
      ScopedStageTimer t(result.timings, "normals"); // the confidence's constraint analysis needs them
      tgt_normals = fe::voxelNormals(tgt_voxels, P.front_end.normal_radius_factor * voxel);
    } catch (const std::exception& e) {
      return fail(result, std::string("FCGF failed: ") + e.what());
    }
    src_valid.assign(src_voxels.size(), 1);
    tgt_valid.assign(tgt_voxels.size(), 1);
  } else {
    const fe::FpfhOptions fo = P.frontEndOptions().fpfh();
    const auto inputNormals = [&](const PairCloud& cloud, const pcl::Indices& rows) {
      return cloud.normals.empty() || !fo.use_input_normals ? std::vector<Eigen::Vector3f>{}
                                                            : fe::gather(cloud.normals, &rows);
    };
    try {
      {
        ScopedStageTimer t(result.timings, "features_source");
        const std::vector<Eigen::Vector3f> normals = inputNormals(source, src_input);
        src_desc = fe::describeFpfh(src_voxels, source.normals.empty() ? nullptr : &normals, source.sensor_origin, fo,
                                    &src_valid);
      }
      {
        ScopedStageTimer t(result.timings, "features_target");
        const std::vector<Eigen::Vector3f> normals = inputNormals(target, tgt_keep);
        tgt_desc = fe::describeFpfh(tgt_voxels, target.normals.empty() ? nullptr : &normals, target.sensor_origin, fo,
                                    &tgt_valid, &tgt_normals);
      }
    } catch (const std::exception& e) {
      return fail(result, std::string("FPFH failed: ") + e.what());
    }
    const auto usable = [](const std::vector<char>& v) { return std::count(v.begin(), v.end(), 1); };
    const long src_ok = usable(src_valid), tgt_ok = usable(tgt_valid);
    if (src_ok < 3 || tgt_ok < 3 || src_ok * 10 < static_cast<long>(src_valid.size()) ||
        tgt_ok * 10 < static_cast<long>(tgt_valid.size()))
      return fail(result, "only " + std::to_string(src_ok) + " of " + std::to_string(src_valid.size()) +
                              " source and " + std::to_string(tgt_ok) + " of " + std::to_string(tgt_valid.size()) +
                              " target voxels have an FPFH descriptor: FPFH needs neighbours within " +
                              std::to_string(P.front_end.normal_radius_factor * voxel) + " m (normals) and " +
                              std::to_string(P.front_end.feature_radius_factor * voxel) +
                              " m (histograms), so the voxel size is probably far below the point spacing");
  }

  // 3. Putative correspondences.
  fe::FeatureMatches matches;
  if (P.front_end.exclude_dominant_plane) {
    ScopedStageTimer t(result.timings, "dominant_plane");
    // The two fits are serial RANSACs of their own: one thread each, within the caller's thread count.
    const double thickness = P.front_end.dominant_plane_distance_factor * voxel;
    std::string errors[2];
#pragma omp parallel for schedule(static, 1)
    for (int side = 0; side < 2; ++side) {
      try {
        fe::excludeDominantPlane(side == 0 ? src_voxels : tgt_voxels, thickness, side == 0 ? src_valid : tgt_valid);
      } catch (const std::exception& e) {
        errors[side] = e.what();
      }
    }
    for (const std::string& e : errors)
      if (!e.empty())
        return fail(result, "dominant plane fit failed: " + e);
  }
  {
    ScopedStageTimer t(result.timings, "matching");
    try {
      matches = fe::matchFeatures(src_desc, tgt_desc, &src_valid, &tgt_valid, P.frontEndOptions().matching());
    } catch (const std::exception& e) {
      return fail(result, std::string("feature matching failed: ") + e.what());
    }
  }
  if (matches.size() < 3)
    return fail(result, "fewer than 3 putative correspondences (" + std::to_string(matches.size()) +
                            "): the descriptors are invalid or the clouds too small");

  const Eigen::Matrix3Xd src_all = gatherAll(src_voxels);
  const Eigen::Matrix3Xd tgt_all = gatherAll(tgt_voxels);
  const Eigen::Matrix3Xd src_pts = gatherPoints(fe::viewOf(src_voxels), matches.source);
  const Eigen::Matrix3Xd tgt_pts = gatherPoints(fe::viewOf(tgt_voxels), matches.target);

  // 4. Weights. A learned stage sees integer voxel coordinates: on clouds spanning far more or
  // far fewer voxels than its training clouds did, it sees shapes it never saw, its weights are
  // not used, and the safeguard decides.
  std::vector<float> weights;
  result.weighting = weighting ? weighting->name() : "none";
  std::string weighting_note;
  bool use_weighting = weighting != nullptr;
  // Measured on the voxels the network sees, not on the input points: a LiDAR scan's points crowd
  // near the sensor, so their median radius is half that of its voxels (and of a voxelised copy).
  result.voxels_across =
      std::min(fe::measureCloudScale(src_voxels).size, fe::measureCloudScale(tgt_voxels).size) / voxel;
  if (weighting && weighting->trainedVoxelSize() > 0.0 &&
      !(result.voxels_across >= P.weighting.network_min_voxels_across &&
        result.voxels_across <= P.weighting.network_max_voxels_across)) {
    std::ostringstream note;
    note << "the network is used on clouds " << P.weighting.network_min_voxels_across << "-"
         << P.weighting.network_max_voxels_across << " voxels across, not on clouds " << result.voxels_across
         << " voxels across (at " << voxel << " m): the safeguard decides; ";
    weighting_note = note.str();
    result.weighting += " (not used)";
    use_weighting = false;
  }
  if (coarse_to_fine) {
    std::ostringstream note;
    note << "the pose was found at the " << voxel << " m voxels read off the clouds and refined by ICP down to "
         << fine_voxel << " m (coarse_to_fine); ";
    weighting_note = note.str();
  }
  if (use_weighting) {
    ScopedStageTimer t(result.timings, "weighting");
    try {
      if (!weighting->computeWeights(src_pts, tgt_pts, voxel, weights))
        weights.clear();
    } catch (const std::exception& e) {
      return fail(result, "the weighting stage '" + weighting->name() + "' failed: " + e.what());
    }
  }

  // 5. DGR path or safeguard.
  const core::DgrSolverOptions solver_options = P.solverOptions();
  core::SafeguardFunction safeguard;
  // The safeguard's pool when it draws among the k nearest descriptors (correspondence randomness).
  Eigen::Matrix3Xd pool_src, pool_tgt;
  std::vector<float> pool_weights;
  if (P.safeguard.method == SafeguardMethod::Prerejective) {
    if (!context.prerejective)
      return fail(result, "the prerejective safeguard needs PCL's point and descriptor types: use "
                          "pcl::DGRRegistration, or another safeguard");
    safeguard = [&](const Eigen::Matrix3Xd&, const Eigen::Matrix3Xd&) {
      return context.prerejective(
          PrerejectiveRequest{src_input, tgt_keep, src_desc, tgt_desc, src_valid, tgt_valid, voxel, P});
    };
  } else if (P.safeguard.correspondence_randomness > 1) {
    fe::FeatureMatches pool;
    {
      ScopedStageTimer t(result.timings, "matching_k_nearest");
      try {
        pool = fe::matchFeaturesKNearest(src_desc, tgt_desc, P.safeguard.correspondence_randomness, &src_valid,
                                         &tgt_valid);
      } catch (const std::exception& e) {
        return fail(result, std::string("feature matching failed: ") + e.what());
      }
    }
    pool_src = gatherPoints(fe::viewOf(src_voxels), pool.source);
    pool_tgt = gatherPoints(fe::viewOf(tgt_voxels), pool.target);
    // The network weighs each source point's nearest match; the other k - 1 are drawn by the
    // safeguard's uniform share only.
    if (!weights.empty() && solver_options.guided_safeguard) {
      std::vector<float> nearest_weight(src_voxels.size(), 0.0f);
      std::vector<int> nearest_target(src_voxels.size(), -1);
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
    core::CandidatePoolOptions pool_options;
    pool_options.ransac = solver_options.ransac;
    pool_options.restarts = P.safeguard.restarts;
    pool_options.landing_threshold = P.inlierThreshold(voxel);
    pool_options.icp.max_correspondence_distance = P.icp.distance_factor * voxel;
    pool_options.icp.max_iterations = P.icp.enabled ? P.icp.max_iterations : 0;
    safeguard = [&, pool_options](const Eigen::Matrix3Xd&, const Eigen::Matrix3Xd&) {
      return core::candidatePoolSafeguard(pool_src, pool_tgt, pool_weights.empty() ? nullptr : &pool_weights, src_all,
                                          tgt_all, pool_options);
    };
  } else if (P.safeguard.disjoint_consensus.alternatives > 0) {
    core::DisjointConsensusOptions disjoint;
    disjoint.ransac = solver_options.ransac;
    disjoint.alternatives = P.safeguard.disjoint_consensus.alternatives;
    disjoint.min_inliers = P.safeguard.min_inliers;
    disjoint.landing_threshold = P.inlierThreshold(voxel);
    disjoint.icp.max_correspondence_distance = P.icp.distance_factor * voxel;
    disjoint.icp.max_iterations = P.icp.enabled ? P.safeguard.disjoint_consensus.icp_iterations : 0;
    // The guide as the default safeguard gets it (weights below the policy's threshold do not guide).
    if (!weights.empty() && solver_options.guided_safeguard)
      for (const float w : weights)
        pool_weights.push_back(w >= solver_options.policy.weight_threshold ? w : 0.0f);
    safeguard = [&, disjoint](const Eigen::Matrix3Xd& s, const Eigen::Matrix3Xd& t) {
      return core::disjointConsensusSafeguard(s, t, pool_weights.empty() ? nullptr : &pool_weights, src_all, tgt_all,
                                              disjoint);
    };
  }
  const core::DgrSolution solution = core::solveDgr(src_pts, tgt_pts, weights, solver_options, safeguard);
  result.timings.append(solution.timings);
  result.weights = solution.weights;
  result.weight_sum = solution.weight_sum;
  result.num_valid_weights = solution.num_valid;
  result.refinement_iterations = solution.refinement.iterations;
  if (solution.path == RegistrationPath::Safeguard || !solution.safeguard.method.empty()) {
    result.safeguard_method = solution.safeguard.method;
    result.safeguard_inliers = solution.safeguard.num_inliers;
    result.safeguard_hypotheses = solution.safeguard.hypotheses;
  }
  result.correspondences.resize(matches.size());
  for (std::size_t k = 0; k < matches.size(); ++k) {
    auto& c = result.correspondences[k];
    c.index_query = src_input[static_cast<std::size_t>(matches.source[k])];
    c.index_match = tgt_keep[static_cast<std::size_t>(matches.target[k])];
    c.weight = solution.weights.empty() ? 0.0f : solution.weights[k];
  }
  // As in SampleConsensusPrerejective, a guess other than the identity is a hypothesis of its own.
  const Eigen::Matrix4f guess = context.guess.cast<float>();
  const bool guess_competes = !guess.isApprox(Eigen::Matrix4f::Identity(), 0.01f);
  if (!solution.converged && !guess_competes)
    return fail(result, "no pose: " + solution.message);

  Eigen::Matrix4d T = solution.transform.matrix();
  RegistrationPath path = solution.path; // the second opinion may replace a network-decided pose
  std::string second_opinion_note;
  if (solution.converged) {
    // 6. Optional ICP on the downsampled clouds.
    if (P.icp.enabled && P.icp.max_iterations > 0) {
      ScopedStageTimer t(result.timings, "icp");
      core::IcpOptions io;
      io.max_correspondence_distance = P.icp.distance_factor * voxel;
      io.max_iterations = P.icp.max_iterations;
      const core::IcpResult icp = core::pointToPointIcp(src_all, tgt_all, core::RigidTransform::fromMatrix(T), io);
      result.icp_converged = icp.ok;
      result.icp_iterations = icp.iterations;
      if (icp.ok)
        T = icp.transform.matrix();
    }

    // 6a. A second opinion when the pose is not trusted: the largest consistent group of matches
    // is not always the true one (a repeated structure, a low overlap), so a few more groups,
    // each from the matches no earlier pose explains, are refined and scored by the calibrated
    // confidence. One of them replaces the pose only when it is clearly more trusted.
    if (P.safeguard.second_opinion.alternatives > 0 && P.confidence.inlier_fraction <= 0.0) {
      ScopedStageTimer t(result.timings, "second_opinion");
      const double thr = P.inlier_threshold_factor * voxel;
      Eigen::Matrix3Xd corr_src(3, static_cast<Eigen::Index>(matches.size())), corr_tgt(3, corr_src.cols());
      for (std::size_t k = 0; k < matches.size(); ++k) {
        corr_src.col(static_cast<Eigen::Index>(k)) = src_all.col(matches.source[k]);
        corr_tgt.col(static_cast<Eigen::Index>(k)) = tgt_all.col(matches.target[k]);
      }
      // The model and threshold step 7 will use (weights present, enough voxels across).
      const bool in_domain = !solution.weights.empty() && result.voxels_across >= P.confidence.min_voxels_across;
      const core::ConfidenceModel& model = in_domain ? P.confidence.model : P.confidence.out_of_domain_model;
      const double min_confidence = in_domain ? P.confidence.min_confidence : P.confidence.out_of_domain_min_confidence;
      const auto confidenceAt = [&](const core::RigidTransform& pose, bool safeguard_path) {
        return model.predict(core::measureConfidenceFeatures(src_all, tgt_all, tgt_normals, corr_src, corr_tgt,
                                                             solution.weights, pose, thr, safeguard_path,
                                                             result.voxels_across));
      };
      const double first = confidenceAt(core::RigidTransform::fromMatrix(T), path == RegistrationPath::Safeguard);
      if (first < min_confidence) {
        core::DisjointConsensusOptions second;
        second.ransac = solver_options.ransac;
        // Each further search draws at most what the first search needed (a group as large as
        // the first is found as fast; the search for a smaller one would otherwise run to the cap).
        second.ransac.max_hypotheses =
            solution.safeguard.hypotheses > 0
                ? std::min(P.safeguard.second_opinion.hypotheses, std::max(1000, solution.safeguard.hypotheses))
                : P.safeguard.second_opinion.hypotheses;
        second.ransac.min_hypotheses = 0;
        second.alternatives = P.safeguard.second_opinion.alternatives;
        second.min_inliers = P.safeguard.min_inliers;
        second.landing_threshold = P.inlierThreshold(voxel);
        second.icp.max_correspondence_distance = P.icp.distance_factor * voxel;
        // Enough ICP to rank (the reference's 30); the winner gets the rest below.
        second.icp.max_iterations = P.icp.enabled ? std::min(P.icp.max_iterations, 30) : 0;
        second.max_ranking_points = 0; // ICP on the whole source, as step 6
        const auto logOdds = [](double c) {
          constexpr double kEps = 1e-12;
          return std::log(std::max(c, kEps)) - std::log(std::max(1.0 - c, kEps));
        };
        const double needed = logOdds(first) + P.safeguard.second_opinion.min_log_odds_gain;
        second.score = [&](const core::RigidTransform& pose) { return confidenceAt(pose, true); };
        if (std::isfinite(P.safeguard.second_opinion.screen_log_odds))
          second.min_score_to_refine = 1.0 / (1.0 + std::exp(P.safeguard.second_opinion.screen_log_odds - needed));
        second.found.push_back(solution.transform);
        std::vector<float> guide; // as the safeguard is guided: weights below the policy's threshold do not guide
        for (const float w : solution.weights)
          guide.push_back(w >= solver_options.policy.weight_threshold ? w : 0.0f);
        core::SafeguardOutcome alternative = core::disjointConsensusSafeguard(
            src_pts, tgt_pts, guide.empty() ? nullptr : &guide, src_all, tgt_all, second);
        double best = alternative.ok ? confidenceAt(alternative.transform, true) : 0.0;
        // Compatibility consensus proposes one more pose, from pairs of matches that keep their
        // distance rather than from samples, judged the same way.
        bool by_compatibility = false;
        if (P.safeguard.second_opinion.compatibility) {
          const core::CompatibilityConsensusResult cc = core::compatibilityConsensus(
              src_pts, tgt_pts, solver_options.compatibility, guide.empty() ? nullptr : &guide);
          const bool screened_out = std::isfinite(second.min_score_to_refine) &&
                                    confidenceAt(cc.transform, true) < second.min_score_to_refine;
          if (cc.ok && !screened_out) {
            core::RigidTransform pose = cc.transform;
            const core::IcpResult icp = core::pointToPointIcp(src_all, tgt_all, pose, second.icp);
            if (icp.ok)
              pose = icp.transform;
            const double c = confidenceAt(pose, true);
            if (c > best) {
              best = c;
              alternative.ok = true;
              alternative.transform = pose;
              by_compatibility = true;
            }
          }
        }
        if (alternative.ok && logOdds(best) > needed) {
          T = alternative.transform.matrix();
          if (P.icp.enabled && P.icp.max_iterations > second.icp.max_iterations) {
            core::IcpOptions io = second.icp;
            io.max_iterations = P.icp.max_iterations - second.icp.max_iterations;
            const core::IcpResult icp = core::pointToPointIcp(src_all, tgt_all, alternative.transform, io);
            if (icp.ok)
              T = icp.transform.matrix();
          }
          path = RegistrationPath::Safeguard;
          result.second_opinion = true;
          std::ostringstream note;
          note << "; the pose found was not trusted (confidence " << first << "): of "
               << P.safeguard.second_opinion.alternatives << " more from disjoint consensus sets"
               << (P.safeguard.second_opinion.compatibility ? " and one from compatibility consensus" : "") << ", "
               << (by_compatibility ? "the last" : "one") << ", trusted at " << best << ", replaced it";
          second_opinion_note = note.str();
        }
      }
    }

    // 6b. Coarse to fine: ICP on the working voxels, the voxel halved from level to level (a pose
    // right to a coarse voxel is too far off for 2 x a fine voxel in one step).
    if (coarse_to_fine) {
      pcl::Indices src_fine, tgt_fine;
      {
        ScopedStageTimer t(result.timings, "voxelize_fine");
        src_fine = fe::voxelDownsampleIndices(source_points, fine_voxel);
        tgt_fine = fe::voxelDownsampleIndices(target_points, fine_voxel);
      }
      result.num_source_points = src_fine.size();
      result.num_target_points = tgt_fine.size();
      ScopedStageTimer t(result.timings, "icp_fine");
      for (const double level : fineIcpLevels(voxel, fine_voxel)) {
        const bool last = level == fine_voxel;
        const Eigen::Matrix3Xd src_level =
            gatherPoints(source_points, last ? src_fine : fe::voxelDownsampleIndices(source_points, level));
        const Eigen::Matrix3Xd tgt_level =
            gatherPoints(target_points, last ? tgt_fine : fe::voxelDownsampleIndices(target_points, level));
        core::IcpOptions io;
        io.max_correspondence_distance = P.icp.distance_factor * level;
        io.max_iterations = P.icp.max_iterations;
        io.min_point_motion = P.icp.fine_min_motion_factor * level;
        const core::IcpResult icp =
            core::pointToPointIcp(src_level, tgt_level, core::RigidTransform::fromMatrix(T), io);
        result.icp_iterations += icp.iterations;
        result.icp_converged = result.icp_converged && icp.ok;
        if (!icp.ok)
          break;
        T = icp.transform.matrix();
      }
    }
  }

  // 7. Inliers as PCL counts them (source points with a target point within the inlier threshold),
  // for the guess's competition and the inlier fraction; confidence at the global stage's voxels
  // (where the confidence model was calibrated).
  ScopedStageTimer evaluate_timer(result.timings, "evaluate");
  result.inlier_threshold = P.inlierThreshold(fine_voxel);
  bool from_guess = !solution.converged;
  if (from_guess)
    T = guess.cast<double>();
  if (guess_competes || P.confidence.inlier_fraction > 0.0) {
    std::vector<Eigen::Matrix4d> poses{T};
    if (guess_competes && !from_guess)
      poses.push_back(guess.cast<double>());
    std::vector<pcl::Indices> counted = countPointInliers(source, target, result.inlier_threshold, poses);
    const bool guess_wins = counted.size() == 2 && counted[1].size() > counted[0].size();
    if (guess_wins) {
      T = poses[1];
      from_guess = true;
    }
    result.inliers = std::move(counted[guess_wins ? 1 : 0]);
    result.inliers_counted = true;
  }
  const std::size_t num_source = subset ? subset->size() : source.points.size;
  const double thr = P.inlier_threshold_factor * voxel;
  const core::RigidTransform final_pose = core::RigidTransform::fromMatrix(T);
  Eigen::Matrix3Xd corr_src(3, static_cast<Eigen::Index>(matches.size())), corr_tgt(3, corr_src.cols());
  int support = 0; // correspondences within the threshold under the final pose
  for (std::size_t k = 0; k < matches.size(); ++k) {
    const auto col = static_cast<Eigen::Index>(k);
    corr_src.col(col) = src_all.col(matches.source[k]);
    corr_tgt.col(col) = tgt_all.col(matches.target[k]);
    support += (final_pose.apply(corr_src.col(col)) - corr_tgt.col(col)).squaredNorm() < thr * thr;
  }
  result.support_inliers = support;
  result.confidence_features =
      core::measureConfidenceFeatures(src_all, tgt_all, tgt_normals, corr_src, corr_tgt, solution.weights, final_pose,
                                      thr, path == RegistrationPath::Safeguard, result.voxels_across);
  result.inlier_ratio = result.confidence_features.inlier_ratio;
  result.overlap = result.confidence_features.fitness;
  const bool in_domain =
      result.confidence_features.unweighted == 0.0 && result.voxels_across >= P.confidence.min_voxels_across;
  const core::ConfidenceModel& confidence_model = in_domain ? P.confidence.model : P.confidence.out_of_domain_model;
  result.confidence = confidence_model.predict(result.confidence_features);
  evaluate_timer.stop();

  // A pose is reported as converged only when the run's own evidence says it is likely right; a
  // weaker one is still returned but not as converged. The caller's acceptance rule when they
  // gave one (SampleConsensusPrerejective's inlier fraction), else the calibrated confidence;
  // either way a pose needs support and a determined geometry.
  const bool caller_rule = P.confidence.inlier_fraction > 0.0;
  double min_confidence = in_domain ? P.confidence.min_confidence : P.confidence.out_of_domain_min_confidence;
  if (result.second_opinion && !from_guess)
    min_confidence = std::max(min_confidence, P.safeguard.second_opinion.min_confidence);
  const bool confident = result.confidence >= min_confidence;
  const std::size_t global_voxels = std::min(src_keep.size(), tgt_keep.size());
  const bool enough_voxels = global_voxels >= static_cast<std::size_t>(P.confidence.min_support_voxels);
  const bool supported = support >= P.confidence.min_support_inliers && enough_voxels;
  const bool degenerate = result.confidence_features.constraint < confidence_model.degenerate_constraint;
  const bool enough_inliers =
      static_cast<double>(result.inliers.size()) >= P.confidence.inlier_fraction * static_cast<double>(num_source);
  result.converged = supported && !degenerate && (caller_rule ? enough_inliers : confident);
  result.path = from_guess ? RegistrationPath::Guess : path;
  result.transformation = T;
  result.message =
      weighting_note + (from_guess ? std::string(solution.converged ? "the initial guess has more inliers than "
                                                                      "the estimated pose: guess kept"
                                                                    : "no pose estimated (" + solution.message +
                                                                          "): the initial guess evaluated")
                                   : solution.message + second_opinion_note);
  if (!result.converged) {
    std::ostringstream why;
    if (degenerate)
      why << "; degenerate geometry: the overlap leaves the pose free along some direction";
    if (!enough_voxels)
      why << "; the pose was found on " << src_keep.size() << " source and " << tgt_keep.size() << " target voxels of "
          << voxel << " m, fewer than min_support_voxels " << P.confidence.min_support_voxels
          << ": the clouds are too small for this voxel size (a smaller one, or 0 to read it off the clouds)";
    else if (!supported)
      why << "; only " << support << " correspondences (of " << matches.size() << ", on " << src_keep.size()
          << " source voxels) agree with the pose, below min_support_inliers " << P.confidence.min_support_inliers
          << ": too little support to trust it";
    if (caller_rule && !enough_inliers)
      why << "; " << result.inliers.size() << " of " << num_source << " source points within "
          << result.inlier_threshold << " m of the target, below the inlier fraction " << P.confidence.inlier_fraction;
    if (!caller_rule && !confident)
      why << "; confidence " << result.confidence << " below "
          << (result.second_opinion && !from_guess ? "the second opinion's min_confidence "
              : in_domain                          ? "min_confidence "
                          : "out_of_domain_min_confidence (no network weights or a coarse cloud) ")
          << min_confidence << " (inlier ratio " << result.inlier_ratio << ", overlap " << result.overlap
          << ", constraint " << result.confidence_features.constraint << ")";
    why << ": pose not trusted";
    result.message += why.str();
  }
  return result;
}

} // namespace

DGRResult registerPair(const PairCloud& source, const PairCloud& target, const DGRParameters& parameters,
                       const PairContext& context)
{
  DGRResult result;
  {
    ScopedStageTimer total_timer(result.timings, "total");
    runPipeline(result, source, target, parameters, context);
  }
  return result;
}

} // namespace pcl_dgr
