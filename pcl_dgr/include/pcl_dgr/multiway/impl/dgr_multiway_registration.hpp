#pragma once

#include <pcl_dgr/core/radius_grid.h>
#include <pcl_dgr/core/random.h>
#include <pcl_dgr/frontend/front_end.h>
#include <pcl_dgr/registration/default_weighting.h>
#include <pcl_dgr/registration/register_pair.h>

#include <pcl/common/point_tests.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl {
namespace registration {

namespace multiway_detail {

inline double secondsSince(std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

template <typename PointT>
Eigen::Matrix3Xd positions(const pcl::PointCloud<PointT>& cloud)
{
  Eigen::Matrix3Xd p(3, static_cast<Eigen::Index>(cloud.size()));
  for (std::size_t k = 0; k < cloud.size(); ++k)
    p.col(static_cast<Eigen::Index>(k)) = cloud[k].getVector3fMap().template cast<double>();
  return p;
}

/// Target points (frame of i) of the source points (frame of j) that lie within the grid's radius
/// of one after T_ij: the correspondences of the edge's information matrix.
inline std::vector<Eigen::Vector3d> alignedCorrespondences(const pcl_dgr::core::RadiusGrid& target_grid,
                                                           const Eigen::Matrix3Xd& target,
                                                           const Eigen::Matrix3Xd& source, const Eigen::Matrix4d& T_ij)
{
  std::vector<Eigen::Vector3d> points;
  const Eigen::Matrix3d R = T_ij.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T_ij.topRightCorner<3, 1>();
  for (Eigen::Index k = 0; k < source.cols(); ++k) {
    const int m = target_grid.nearest(R * source.col(k) + t);
    if (m >= 0)
      points.push_back(target.col(m));
  }
  return points;
}

} // namespace multiway_detail

template <typename PointT>
int DGRMultiwayRegistration<PointT>::addPointCloud(const PointCloudConstPtr& cloud)
{
  clouds_.push_back(cloud);
  return static_cast<int>(clouds_.size()) - 1;
}

template <typename PointT>
void DGRMultiwayRegistration<PointT>::clear()
{
  clouds_.clear();
  odometry_.clear();
  initial_poses_.clear();
  voxels_.clear();
  poses_.clear();
  edges_.clear();
  result_ = DGRMultiwayResult();
}

template <typename PointT>
void DGRMultiwayRegistration<PointT>::addOdometryEdge(int i, int j, const Eigen::Matrix4d& T_ij)
{
  odometry_.push_back({i, j, T_ij});
}

template <typename PointT>
bool DGRMultiwayRegistration<PointT>::fail(const std::string& message)
{
  result_.success = false;
  result_.message = message;
  poses_.clear();
  return false;
}

template <typename PointT>
std::vector<std::pair<int, int>> DGRMultiwayRegistration<PointT>::candidatePairs() const
{
  const int n = static_cast<int>(clouds_.size());
  const MultiwayPairPolicy& policy = parameters_.pairs;
  std::set<std::pair<int, int>> pairs;
  if (n <= policy.all_pairs_up_to) {
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        pairs.insert({i, j});
  } else {
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j <= std::min(n - 1, i + policy.sequence_window); ++j)
        pairs.insert({i, j});
    // Loop candidates need the descriptors, which exist only after the front end ran.
    if (policy.loop_candidates > 0 && voxels_.size() == clouds_.size() &&
        global_descriptors_.size() == clouds_.size()) {
      for (int i = 0; i < n; ++i) {
        std::vector<std::pair<double, int>> nearest;
        for (int j = 0; j < n; ++j)
          if (std::abs(i - j) > policy.sequence_window)
            nearest.push_back(
                {(global_descriptors_[static_cast<std::size_t>(i)] - global_descriptors_[static_cast<std::size_t>(j)])
                     .squaredNorm(),
                 j});
        const std::size_t k = std::min<std::size_t>(nearest.size(), static_cast<std::size_t>(policy.loop_candidates));
        std::partial_sort(nearest.begin(), nearest.begin() + static_cast<long>(k), nearest.end());
        for (std::size_t m = 0; m < k; ++m)
          pairs.insert({std::min(i, nearest[m].second), std::max(i, nearest[m].second)});
      }
    }
  }
  if (n > policy.all_pairs_up_to && policy.odometry_candidates > 0) {
    const std::vector<Eigen::Vector3d> where = estimatedPositions();
    for (int i = 0; i < n; ++i) {
      if (!where[static_cast<std::size_t>(i)].allFinite())
        continue;
      std::vector<std::pair<double, int>> nearest;
      for (int j = 0; j < n; ++j) {
        const double d = (where[static_cast<std::size_t>(i)] - where[static_cast<std::size_t>(j)]).norm();
        if (std::abs(i - j) > policy.sequence_window && d <= policy.odometry_radius) // NaN fails the test
          nearest.push_back({d, j});
      }
      const std::size_t k = std::min<std::size_t>(nearest.size(), static_cast<std::size_t>(policy.odometry_candidates));
      std::partial_sort(nearest.begin(), nearest.begin() + static_cast<long>(k), nearest.end());
      for (std::size_t m = 0; m < k; ++m)
        pairs.insert({std::min(i, nearest[m].second), std::max(i, nearest[m].second)});
    }
  }
  if (!parameters_.odometry_refinement.enabled)
    for (const Odometry& o : odometry_)
      pairs.erase({std::min(o.i, o.j), std::max(o.i, o.j)});
  return {pairs.begin(), pairs.end()};
}

template <typename PointT>
std::vector<Eigen::Vector3d> DGRMultiwayRegistration<PointT>::estimatedPositions() const
{
  const std::size_t n = clouds_.size();
  if (initial_poses_.size() == n) {
    std::vector<Eigen::Vector3d> where;
    for (const Eigen::Matrix4d& T : initial_poses_)
      where.push_back(T.topRightCorner<3, 1>());
    return where;
  }
  // The odometry edges chained outwards from fragment 0 (p_0 = P_j p_j with P_j = P_i T_ij).
  std::vector<Eigen::Matrix4d> pose(n, Eigen::Matrix4d::Constant(std::numeric_limits<double>::quiet_NaN()));
  if (n == 0)
    return {};
  pose[0] = Eigen::Matrix4d::Identity();
  for (bool grown = true; grown;) {
    grown = false;
    for (const Odometry& o : odometry_) {
      const auto i = static_cast<std::size_t>(o.i), j = static_cast<std::size_t>(o.j);
      if (i >= n || j >= n)
        continue;
      if (pose[i].allFinite() && !pose[j].allFinite()) {
        pose[j] = pose[i] * o.transform;
        grown = true;
      } else if (pose[j].allFinite() && !pose[i].allFinite()) {
        pose[i] = pose[j] * o.transform.inverse();
        grown = true;
      }
    }
  }
  std::vector<Eigen::Vector3d> where;
  for (const Eigen::Matrix4d& T : pose)
    where.push_back(T.topRightCorner<3, 1>());
  return where;
}

template <typename PointT>
bool DGRMultiwayRegistration<PointT>::compute()
{
  namespace mw = pcl_dgr::multiway;
  const auto start = std::chrono::steady_clock::now();
  result_ = DGRMultiwayResult();
  edges_.clear();
  poses_.clear();
  voxels_.clear();
  global_descriptors_.clear();
  initial_graph_ = pcl_dgr::multiway::PoseGraph();
  graph_edge_of_.clear();
  const int n = static_cast<int>(clouds_.size());

  // Validation: everything that would make a pose meaningless is refused up front.
  if (n < 2)
    return fail("multi-way registration needs at least two clouds, got " + std::to_string(n));
  for (int k = 0; k < n; ++k) {
    const auto& cloud = clouds_[static_cast<std::size_t>(k)];
    if (!cloud || cloud->empty())
      return fail("cloud " + std::to_string(k) + " is empty");
    std::size_t finite = 0;
    for (const PointT& p : *cloud)
      finite += pcl::isFinite(p) ? 1 : 0;
    if (finite == 0)
      return fail("cloud " + std::to_string(k) + " has no finite point");
  }
  if (const std::string problem = parameters_.pairwise.validate(); !problem.empty())
    return fail("invalid pairwise parameters: " + problem);
  if (!(parameters_.information_distance_factor > 0) || parameters_.min_edge_correspondences < 1 ||
      parameters_.pairs.all_pairs_up_to < 0 || parameters_.pairs.sequence_window < 1 ||
      parameters_.pairs.loop_candidates < 0 || parameters_.pairs.odometry_candidates < 0 ||
      !(parameters_.pairs.odometry_radius > 0))
    return fail("invalid multi-way parameters: the information distance, the minimum edge correspondences, the "
                "sequence window and the odometry radius must be positive, the other counts non-negative");
  if (!(parameters_.odometry_refinement.information_scale > 0) ||
      !std::isfinite(parameters_.odometry_refinement.information_scale))
    return fail("invalid multi-way parameters: odometry_refinement.information_scale must be positive and finite, "
                "got " +
                std::to_string(parameters_.odometry_refinement.information_scale));
  if (parameters_.graph.max_correspondence_distance !=
      pcl_dgr::multiway::PoseGraphOptions{}.max_correspondence_distance)
    return fail("invalid multi-way parameters: graph.max_correspondence_distance follows the voxel; set "
                "information_distance_factor instead");
  for (const Odometry& o : odometry_)
    if (o.i < 0 || o.j < 0 || o.i >= n || o.j >= n || o.i == o.j || !o.transform.allFinite())
      return fail("odometry edge (" + std::to_string(o.i) + ", " + std::to_string(o.j) +
                  ") does not join two of the clouds or is not finite");
  if (!initial_poses_.empty()) {
    if (static_cast<int>(initial_poses_.size()) != n)
      return fail("initial poses: " + std::to_string(initial_poses_.size()) + " given for " + std::to_string(n) +
                  " clouds");
    for (const Eigen::Matrix4d& T : initial_poses_)
      if (!T.allFinite())
        return fail("initial poses: a pose is not finite");
  }

  const double voxel = parameters_.pairwise.voxel_size;
  const int threads =
#ifdef _OPENMP
      parameters_.pairwise.threads > 0 ? parameters_.pairwise.threads : omp_get_max_threads();
#else
      1;
#endif

  // 1. Each fragment is voxelised and described once, not once per pair.
  auto stage = std::chrono::steady_clock::now();
  pcl_dgr::frontend::FrontEndOptions front = parameters_.pairwise.frontEndOptions();
  front.threads = static_cast<unsigned int>(threads);
  std::vector<pcl_dgr::frontend::FeatureMatrix> descriptors(static_cast<std::size_t>(n));
  std::vector<Eigen::Matrix3Xd> positions(static_cast<std::size_t>(n));
  std::vector<std::unique_ptr<pcl_dgr::core::RadiusGrid>> grids(static_cast<std::size_t>(n));
  const double information_distance = parameters_.information_distance_factor * voxel;
  try {
    for (int k = 0; k < n; ++k) {
      pcl_dgr::frontend::FrontEndCloud<PointT> prepared =
          pcl_dgr::frontend::prepareCloud<PointT>(clouds_[static_cast<std::size_t>(k)], front);
      voxels_.push_back(prepared.voxels);
      descriptors[static_cast<std::size_t>(k)] = prepared.descriptors;
      Eigen::VectorXd mean = Eigen::VectorXd::Zero(prepared.descriptors.cols());
      std::size_t valid = 0;
      for (Eigen::Index r = 0; r < prepared.descriptors.rows(); ++r)
        if (prepared.valid[static_cast<std::size_t>(r)]) {
          mean += prepared.descriptors.row(r).transpose().template cast<double>();
          ++valid;
        }
      global_descriptors_.push_back(valid ? Eigen::VectorXd(mean / static_cast<double>(valid)) : mean);
      positions[static_cast<std::size_t>(k)] = multiway_detail::positions(*prepared.voxels);
      grids[static_cast<std::size_t>(k)] =
          std::make_unique<pcl_dgr::core::RadiusGrid>(positions[static_cast<std::size_t>(k)], information_distance);
    }
  } catch (const std::exception& e) {
    return fail(std::string("front end failed: ") + e.what());
  }
  result_.seconds_features = multiway_detail::secondsSince(stage);

  // 2. Pairwise registrations, in parallel over pairs (each one single-threaded, seeded by its
  // pair, so the result does not depend on the thread count or the order the pairs finish in).
  stage = std::chrono::steady_clock::now();
  const std::vector<std::pair<int, int>> pairs = candidatePairs();
  for (const Odometry& o : odometry_) {
    MultiwayEdge edge;
    edge.i = o.i;
    edge.j = o.j;
    edge.transformation = o.transform;
    edge.odometry = true;
    edge.converged = true;
    edge.confidence = 1.0;
    edge.message = "odometry given by the caller";
    edges_.push_back(edge);
  }
  const std::size_t first_registered = edges_.size();
  edges_.resize(first_registered + pairs.size());
  std::size_t done = 0;
  std::string failure;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long p = 0; p < static_cast<long>(pairs.size()); ++p) {
    MultiwayEdge& edge = edges_[first_registered + static_cast<std::size_t>(p)];
    edge.i = pairs[static_cast<std::size_t>(p)].first;
    edge.j = pairs[static_cast<std::size_t>(p)].second;
    const auto pair_start = std::chrono::steady_clock::now();
    try {
      pcl_dgr::DGRParameters pairwise = parameters_.pairwise;
      pairwise.front_end.downsample = false; // the fragments are voxelised already
      pairwise.threads = 1;
      pairwise.seed =
          pcl_dgr::core::CounterRng(parameters_.pairwise.seed,
                                    static_cast<std::uint64_t>(edge.i) * 1000003u + static_cast<std::uint64_t>(edge.j))
              .next();
      const std::size_t source = static_cast<std::size_t>(edge.j), target = static_cast<std::size_t>(edge.i);
      pcl_dgr::PairCloud source_cloud, target_cloud;
      source_cloud.points = pcl_dgr::frontend::pointsOf(*voxels_[source]);
      source_cloud.descriptors = pcl_dgr::descriptorRowsOf(descriptors[source]);
      target_cloud.points = pcl_dgr::frontend::pointsOf(*voxels_[target]);
      target_cloud.descriptors = pcl_dgr::descriptorRowsOf(descriptors[target]);
      const pcl_dgr::core::InlierWeighting::Ptr weighting = pcl_dgr::defaultWeighting();
      pcl_dgr::PairContext context;
      context.weighting = weighting.get();
      const pcl_dgr::DGRResult r = pcl_dgr::registerPair(source_cloud, target_cloud, pairwise, context);
      edge.registered = true;
      edge.converged = r.converged;
      edge.confidence = r.confidence;
      edge.path = r.path;
      edge.transformation = r.transformation;
      edge.message = r.message;
    } catch (const std::exception& e) {
#pragma omp critical(pcl_dgr_multiway_failure)
      failure = "pair (" + std::to_string(edge.i) + ", " + std::to_string(edge.j) + "): " + e.what();
    }
    edge.seconds = multiway_detail::secondsSince(pair_start);
#pragma omp critical(pcl_dgr_multiway_progress)
    {
      ++done;
      if (progress_)
        progress_(done, pairs.size());
    }
  }
  if (!failure.empty())
    return fail("pairwise registration failed: " + failure);
  result_.pairs_registered = static_cast<int>(pairs.size());
  result_.seconds_pairs = multiway_detail::secondsSince(stage);

  // 3. The pose graph: converged registrations and the caller's odometry, each with an
  // information matrix from its aligned fragments.
  stage = std::chrono::steady_clock::now();
  mw::PoseGraph graph;
  graph.nodes.assign(static_cast<std::size_t>(n), Eigen::Matrix4d::Identity());
  std::vector<int> graph_edge_of(edges_.size(), -1);
  std::vector<double> scores;
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    MultiwayEdge& edge = edges_[e];
    if (!edge.converged) {
      if (edge.registered)
        edge.message = "not in the graph: the registration did not converge (" + edge.message + ")";
      continue;
    }
    const std::vector<Eigen::Vector3d> points = multiway_detail::alignedCorrespondences(
        *grids[static_cast<std::size_t>(edge.i)], positions[static_cast<std::size_t>(edge.i)],
        positions[static_cast<std::size_t>(edge.j)], edge.transformation);
    edge.correspondences = static_cast<int>(points.size());
    if (edge.correspondences < parameters_.min_edge_correspondences) {
      edge.message = "not in the graph: " + std::to_string(edge.correspondences) + " correspondences within " +
                     std::to_string(information_distance) + " m after the pose (need " +
                     std::to_string(parameters_.min_edge_correspondences) + ")";
      continue;
    }
    mw::PoseGraphEdge g;
    g.i = edge.i;
    g.j = edge.j;
    g.transform = edge.transformation;
    g.information = mw::informationFromPoints(points);
    if (edge.odometry)
      g.information *=
          parameters_.odometry_refinement.enabled ? parameters_.odometry_refinement.information_scale : 1.0;
    g.uncertain = !edge.odometry;
    graph_edge_of[e] = static_cast<int>(graph.edges.size());
    graph.edges.push_back(g);
    scores.push_back(edge.odometry ? 2.0 : edge.confidence);
    edge.in_graph = true;
  }
  result_.edges_in_graph = static_cast<int>(graph.edges.size());

  if (initial_poses_.empty()) {
    mw::initialisePosesFromSpanningTree(graph, scores, 0);
  } else {
    // The caller's guesses, expressed relative to fragment 0 as the result is.
    const Eigen::Matrix4d to_first = initial_poses_[0].inverse();
    for (int k = 0; k < n; ++k)
      graph.nodes[static_cast<std::size_t>(k)] = to_first * initial_poses_[static_cast<std::size_t>(k)];
  }
  initial_graph_ = graph;
  graph_edge_of_ = graph_edge_of;
  result_.seconds_graph = multiway_detail::secondsSince(stage);
  const bool placed_all = optimizeGraph(parameters_.graph);
  result_.seconds_total = multiway_detail::secondsSince(start);
  return placed_all;
}

template <typename PointT>
bool DGRMultiwayRegistration<PointT>::reoptimize(const pcl_dgr::multiway::PoseGraphOptions& options)
{
  if (initial_graph_.nodes.size() != clouds_.size() || clouds_.size() < 2)
    return fail("reoptimize() needs a successful compute() first");
  return optimizeGraph(options);
}

template <typename PointT>
bool DGRMultiwayRegistration<PointT>::optimizeGraph(const pcl_dgr::multiway::PoseGraphOptions& graph_options)
{
  namespace mw = pcl_dgr::multiway;
  const auto stage = std::chrono::steady_clock::now();
  const int n = static_cast<int>(clouds_.size());
  mw::PoseGraph graph = initial_graph_;
  for (std::size_t e = 0; e < edges_.size(); ++e)
    if (graph_edge_of_[e] >= 0)
      graph.edges[static_cast<std::size_t>(graph_edge_of_[e])].uncertain =
          !edges_[e].odometry && !(parameters_.certain_sequence_neighbours && std::abs(edges_[e].i - edges_[e].j) == 1);
  mw::PoseGraphOptions options = graph_options;
  options.max_correspondence_distance = parameters_.information_distance_factor * parameters_.pairwise.voxel_size;
  options.reference_node = 0;
  try {
    result_.graph = mw::optimizePoseGraph(graph, options);
  } catch (const std::exception& e) {
    return fail(std::string("pose graph optimisation failed: ") + e.what());
  }
  result_.edges_pruned = 0;
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    if (graph_edge_of_[e] < 0)
      continue;
    const mw::PoseGraphEdge& g = graph.edges[static_cast<std::size_t>(graph_edge_of_[e])];
    edges_[e].kept = g.kept;
    edges_[e].line_process = g.line_process;
    if (!g.kept) {
      edges_[e].message = "pruned by the pose graph (line process below the threshold)";
      ++result_.edges_pruned;
    } else if (!edges_[e].odometry) {
      edges_[e].message = "kept by the pose graph";
    }
  }
  result_.seconds_graph += multiway_detail::secondsSince(stage);

  result_.placed = result_.graph.connected;
  poses_.assign(static_cast<std::size_t>(n), Eigen::Matrix4d::Constant(std::numeric_limits<double>::quiet_NaN()));
  int placed = 0;
  std::string missing;
  for (int k = 0; k < n; ++k)
    if (result_.placed[static_cast<std::size_t>(k)]) {
      poses_[static_cast<std::size_t>(k)] = graph.nodes[static_cast<std::size_t>(k)];
      ++placed;
    } else {
      missing += (missing.empty() ? "" : ", ") + std::to_string(k);
    }
  result_.success = placed == n;
  result_.message = result_.success
                        ? "all " + std::to_string(n) + " fragments placed; " + std::to_string(result_.edges_in_graph) +
                              " of " + std::to_string(edges_.size()) + " edges in the graph, " +
                              std::to_string(result_.edges_pruned) + " pruned"
                        : "fragment(s) " + missing +
                              " not placed: no registration that the optimiser kept joins them "
                              "to fragment 0";
  return result_.success;
}

} // namespace registration
} // namespace pcl
