#include "benchmark/multiway_open3d.h"

#ifdef PCL_DGR_HAVE_OPEN3D
#include <open3d/Open3D.h>
#endif

#include <chrono>
#include <queue>
#include <stdexcept>

namespace pcl_dgr_bench {

#ifdef PCL_DGR_HAVE_OPEN3D

bool open3dMultiwayAvailable() { return true; }

Open3dMultiwayResult runOpen3dMultiway(const std::vector<std::string>& files, double voxel, std::uint64_t seed,
                                       int iterations)
{
  namespace reg = open3d::pipelines::registration;
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = files.size();
  std::vector<std::shared_ptr<open3d::geometry::PointCloud>> down(n);
  std::vector<std::shared_ptr<reg::Feature>> features(n);
  for (std::size_t k = 0; k < n; ++k) {
    open3d::geometry::PointCloud cloud;
    if (!open3d::io::ReadPointCloud(files[k], cloud) || cloud.IsEmpty())
      throw std::runtime_error("Open3D cannot read '" + files[k] + "'");
    down[k] = cloud.VoxelDownSample(voxel);
    down[k]->EstimateNormals(open3d::geometry::KDTreeSearchParamHybrid(2.0 * voxel, 30));
    features[k] = reg::ComputeFPFHFeature(*down[k], open3d::geometry::KDTreeSearchParamHybrid(5.0 * voxel, 100));
  }
  open3d::utility::random::Seed(static_cast<int>(seed));
  reg::PoseGraph graph;
  graph.nodes_.assign(n, reg::PoseGraphNode(Eigen::Matrix4d::Identity()));
  std::vector<Eigen::Matrix4d> odometry(n, Eigen::Matrix4d::Identity());
  std::vector<char> chained(n, 0);
  chained[0] = 1;
  for (std::size_t s = 0; s < n; ++s)
    for (std::size_t t = s + 1; t < n; ++t) {
      const double dist = 1.5 * voxel;
      reg::CorrespondenceCheckerBasedOnEdgeLength edge(0.9);
      reg::CorrespondenceCheckerBasedOnDistance distance(dist);
      std::vector<std::reference_wrapper<const reg::CorrespondenceChecker>> checkers = {edge, distance};
      // Source t onto target s: p_s = T p_t, an edge (t -> s) in Open3D's convention.
      const reg::RegistrationResult r = reg::RegistrationRANSACBasedOnFeatureMatching(
          *down[t], *down[s], *features[t], *features[s], true, dist, reg::TransformationEstimationPointToPoint(false),
          3, checkers, reg::RANSACConvergenceCriteria(iterations, 0.999));
      if (r.transformation_.isIdentity(1e-12))
        continue;
      const Eigen::Matrix6d information =
          reg::GetInformationMatrixFromPointClouds(*down[t], *down[s], 1.4 * voxel, r.transformation_);
      const double smaller = static_cast<double>(std::min(down[t]->points_.size(), down[s]->points_.size()));
      if (information(5, 5) / smaller < 0.3)
        continue;
      const bool neighbours = t == s + 1;
      graph.edges_.emplace_back(static_cast<int>(t), static_cast<int>(s), r.transformation_, information, !neighbours);
      if (neighbours && chained[s]) {
        odometry[t] = odometry[s] * r.transformation_;
        chained[t] = 1;
      }
    }
  for (std::size_t k = 0; k < n; ++k)
    graph.nodes_[k].pose_ = odometry[k];
  const int edges_before = static_cast<int>(graph.edges_.size());
  reg::GlobalOptimizationOption option(1.4 * voxel, 0.25, 5.0, 0);
  reg::GlobalOptimization(graph, reg::GlobalOptimizationLevenbergMarquardt(),
                          reg::GlobalOptimizationConvergenceCriteria(), option);

  Open3dMultiwayResult out;
  out.edges = edges_before;
  out.pruned = edges_before - static_cast<int>(graph.edges_.size()); // the optimiser drops what it prunes
  // Connectivity through the edges the optimiser kept (it removes the pruned ones).
  std::vector<std::vector<int>> adjacent(n);
  for (const auto& e : graph.edges_) {
    adjacent[static_cast<std::size_t>(e.source_node_id_)].push_back(e.target_node_id_);
    adjacent[static_cast<std::size_t>(e.target_node_id_)].push_back(e.source_node_id_);
  }
  out.placed.assign(n, 0);
  out.placed[0] = 1;
  std::queue<int> open;
  open.push(0);
  while (!open.empty()) {
    const int k = open.front();
    open.pop();
    for (int m : adjacent[static_cast<std::size_t>(k)])
      if (!out.placed[static_cast<std::size_t>(m)]) {
        out.placed[static_cast<std::size_t>(m)] = 1;
        open.push(m);
      }
  }
  const Eigen::Matrix4d to_first = graph.nodes_[0].pose_.inverse();
  for (std::size_t k = 0; k < n; ++k)
    out.poses.push_back(to_first * graph.nodes_[k].pose_);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

#else

bool open3dMultiwayAvailable() { return false; }

Open3dMultiwayResult runOpen3dMultiway(const std::vector<std::string>&, double, std::uint64_t, int)
{
  throw std::runtime_error("the benchmark was built without Open3D (apt-get install libopen3d-dev)");
}

#endif

} // namespace pcl_dgr_bench
