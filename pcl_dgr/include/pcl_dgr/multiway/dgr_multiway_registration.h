#pragma once
/// @file Multi-way registration: pairwise DGR between many fragments, then a robust pose graph
/// (the paper's section 5), for PCL mapping and reconstruction code.

#include <pcl_dgr/multiway/pose_graph.h>
#include <pcl_dgr/registration/dgr_parameters.h>
#include <pcl_dgr/registration/dgr_registration.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl {
namespace registration {

/// @brief Which fragment pairs are registered.
struct MultiwayPairPolicy {
  /// Every pair when there are at most this many fragments ...
  int all_pairs_up_to = 40;
  /// ... otherwise the fragments within this distance in input order (a sequence) ...
  int sequence_window = 3;
  /// ... plus, per fragment, this many others whose mean FPFH (a global descriptor that does not
  /// depend on the frame) is closest: the loop-closure candidates ...
  int loop_candidates = 6;
  /// ... plus, where the caller's odometry (addOdometryEdge) or initial poses place the
  /// fragments, this many others nearest to each by that estimate and within odometry_radius,
  /// outside the sequence window: how LiDAR mapping finds revisits while the drift is small.
  /// On synthetic drives (benchmarks/results/loop_closure) 3 of these registered 77 % of the
  /// revisits, 6 mean-FPFH candidates 37 % with 2.5 times the registrations.
  int odometry_candidates = 0;
  double odometry_radius = 30.0; ///< metres between the estimated positions
};

/// @brief Settings of DGRMultiwayRegistration.
struct DGRMultiwayParameters {
  /// Each pairwise registration. Its `threads` is the team that registers pairs in parallel (each
  /// pair on one thread) and its `seed` the seed each pair's own is derived from, so that results
  /// do not depend on the thread count; `front_end.downsample` applies once per cloud, not per pair.
  pcl_dgr::DGRParameters pairwise = pairwiseFrom(pcl_dgr::DGRParameters::indoor());
  /// @brief A pairwise preset as multi-way uses it: without the second opinion
  /// (`safeguard.second_opinion`). Most pairs of a scan set do not overlap, and searching three
  /// more groups for each of them took a 30-fragment room from 22.8 to 40 s for the same
  /// trajectory (ATE 0.024 m either way; benchmarks/README.md, "Second opinion"). Where the pairs
  /// are chosen to overlap (a LiDAR sequence's odometry candidates), the preset as it is may be
  /// the better choice.
  static pcl_dgr::DGRParameters pairwiseFrom(pcl_dgr::DGRParameters preset)
  {
    preset.safeguard.second_opinion.alternatives = 0;
    return preset;
  }
  MultiwayPairPolicy pairs;
  /// Correspondences of the information matrices: points closer than this factor x voxel after
  /// the pairwise pose (Open3D's multi-way tutorial: 1.5 voxels).
  double information_distance_factor = 1.5;
  /// A converged pair enters the graph only with at least this many such correspondences.
  int min_edge_correspondences = 30;
  pcl_dgr::multiway::PoseGraphOptions
      graph; ///< max_correspondence_distance follows the factor (compute() refuses another)
  /// The clouds were added in acquisition order: the registrations of neighbours (k, k + 1) are
  /// certain edges (never pruned), as odometry in Open3D's reconstruction system. Off by default:
  /// then every registration may be pruned.
  bool certain_sequence_neighbours = false;
  /// The caller's odometry, refined by registration: each odometry pair is registered as well and
  /// enters the graph as an ordinary (uncertain) edge beside the certain odometry edge, whose
  /// information is scaled by information_scale, so that where the registrations are right they
  /// set the pose and where one is wrong the line process prunes it while the odometry keeps the
  /// chain. A drifting odometry at full weight pulls the graph away from its loop closures. Off by
  /// default: the odometry is taken as given. (Replacing the odometry by a registration within
  /// 1 m / 5 deg of it was tried: a registration 0.4-0.5 m off then became certain, and the ATE of
  /// one drive doubled.)
  struct OdometryRefinement {
    bool enabled = false;
    double information_scale = 0.1; ///< 0.01 measured worse on two drives of three, 1 no better
  } odometry_refinement;
};

/// @brief One pair: what its registration found and what the optimiser did with it.
struct MultiwayEdge {
  int i = 0; ///< target fragment
  int j = 0; ///< source fragment: transformation maps j into i (p_i = T p_j)
  Eigen::Matrix4d transformation = Eigen::Matrix4d::Identity();
  bool odometry = false;   ///< given by the caller (addOdometryEdge), not registered
  bool registered = false; ///< the pairwise registration ran
  bool converged = false;  ///< the pairwise registration's verdict (confidence >= its threshold)
  double confidence = 0.0;
  pcl_dgr::core::RegistrationPath path = pcl_dgr::core::RegistrationPath::None;
  int correspondences = 0;   ///< of the information matrix
  bool in_graph = false;     ///< entered the pose graph
  bool kept = false;         ///< in the graph and not pruned by the optimiser
  double line_process = 0.0; ///< optimiser's weight in [0, 1] (1 for certain edges)
  double seconds = 0.0;      ///< wall time of the pairwise registration
  std::string message;       ///< the registration's message, or why the edge is not in the graph
};

/// @brief What compute() did.
struct DGRMultiwayResult {
  bool success = false; ///< every fragment placed
  std::string message;
  std::vector<char> placed; ///< per fragment: connected to fragment 0 through kept edges
  int pairs_registered = 0, edges_in_graph = 0, edges_pruned = 0;
  pcl_dgr::multiway::PoseGraphSummary graph;
  double seconds_features = 0, seconds_pairs = 0, seconds_graph = 0, seconds_total = 0;
};

/** \brief Globally consistent poses for many clouds: pairwise pcl::DGRRegistration between the
 * candidate pairs (each fragment voxelised and described once), information matrices from the
 * aligned clouds, and a pose graph with line processes that prunes wrong registrations.
 *
 * \code
 *   pcl::registration::DGRMultiwayRegistration<pcl::PointXYZ> multiway;
 *   for (const auto& cloud : fragments) multiway.addPointCloud(cloud);
 *   if (!multiway.compute()) std::cerr << multiway.getResult().message << "\n";
 *   const auto& poses = multiway.getPoses(); // p_0 = poses[k] * p_k
 * \endcode
 *
 * Poses map each fragment into the frame of the first one. A fragment that no kept edge joins to
 * the first is not placed: getResult().placed says so and its pose is NaN, never the identity.
 */
template <typename PointT>
class DGRMultiwayRegistration {
public:
  using PointCloud = pcl::PointCloud<PointT>;
  using PointCloudConstPtr = typename PointCloud::ConstPtr;
  using Ptr = std::shared_ptr<DGRMultiwayRegistration<PointT>>;
  using ConstPtr = std::shared_ptr<const DGRMultiwayRegistration<PointT>>;
  /// (pairs done, pairs total); called from one thread at a time.
  using ProgressCallback = std::function<void(std::size_t, std::size_t)>;

  DGRMultiwayRegistration() = default;

  /// \brief Adds a fragment; returns its index. Clouds are validated by compute().
  int addPointCloud(const PointCloudConstPtr& cloud);
  std::size_t getNumberOfClouds() const { return clouds_.size(); }
  /// \brief Forgets clouds, odometry, guesses and results.
  void clear();

  /// \brief A relative pose the caller trusts (from a tracker): p_i = T_ij p_j. It enters the
  /// graph as a certain edge (never pruned) with an information matrix from the aligned clouds,
  /// and the pair is not registered.
  void addOdometryEdge(int i, int j, const Eigen::Matrix4d& T_ij);
  /// \brief Initial poses (p_0 = T_k p_k) instead of the spanning tree of the best registrations.
  void setInitialPoses(const std::vector<Eigen::Matrix4d>& poses) { initial_poses_ = poses; }

  void setParameters(const DGRMultiwayParameters& parameters) { parameters_ = parameters; }
  const DGRMultiwayParameters& getParameters() const { return parameters_; }
  void setProgressCallback(const ProgressCallback& callback) { progress_ = callback; }

  /// \brief The pairs compute() registers under the current policy (i < j), in order.
  std::vector<std::pair<int, int>> candidatePairs() const;

  /// \brief Registers the candidate pairs and optimises the graph. Returns getResult().success;
  /// on bad input (fewer than two clouds, an empty or non-finite cloud, a bad odometry edge or
  /// guess) returns false with the reason in getResult().message and no poses.
  bool compute();

  /// \brief Optimises the graph of the last compute() again with other options (for example
  /// plain least squares), without registering the pairs again.
  bool reoptimize(const pcl_dgr::multiway::PoseGraphOptions& options);

  const std::vector<Eigen::Matrix4d>& getPoses() const { return poses_; }
  const std::vector<MultiwayEdge>& getEdges() const { return edges_; }
  const DGRMultiwayResult& getResult() const { return result_; }
  /// \brief The voxelised fragments the registrations used (after compute()).
  const std::vector<typename PointCloud::Ptr>& getVoxelisedClouds() const { return voxels_; }

private:
  struct Odometry {
    int i, j;
    Eigen::Matrix4d transform;
  };
  bool fail(const std::string& message);
  /// Where the initial poses, else the odometry chained from fragment 0, put each fragment
  /// (NaN where neither reaches).
  std::vector<Eigen::Vector3d> estimatedPositions() const;
  bool optimizeGraph(const pcl_dgr::multiway::PoseGraphOptions& options);

  std::vector<PointCloudConstPtr> clouds_;
  std::vector<Odometry> odometry_;
  std::vector<Eigen::Matrix4d> initial_poses_;
  DGRMultiwayParameters parameters_;
  ProgressCallback progress_;

  std::vector<typename PointCloud::Ptr> voxels_;
  std::vector<Eigen::VectorXd> global_descriptors_; ///< mean FPFH per fragment (loop candidates)
  std::vector<Eigen::Matrix4d> poses_;
  std::vector<MultiwayEdge> edges_;
  pcl_dgr::multiway::PoseGraph initial_graph_; ///< the graph before optimisation (for reoptimize())
  std::vector<int> graph_edge_of_;             ///< per edge of edges_: its index in the graph, or -1
  DGRMultiwayResult result_;
};

} // namespace registration
} // namespace pcl

#include <pcl_dgr/multiway/impl/dgr_multiway_registration.hpp>

extern template class PCL_DGR_INSTANTIATION pcl::registration::DGRMultiwayRegistration<pcl::PointXYZ>;
extern template class PCL_DGR_INSTANTIATION pcl::registration::DGRMultiwayRegistration<pcl::PointXYZRGB>;
extern template class PCL_DGR_INSTANTIATION pcl::registration::DGRMultiwayRegistration<pcl::PointNormal>;

PCL_DGR_API_END
