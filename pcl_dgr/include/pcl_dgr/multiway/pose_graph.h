#pragma once
/// @file A pose graph of fragments and its robust optimisation (Choi, Zhou, Koltun, CVPR 2015:
/// line processes over SE(3) edges), solved with Ceres. No PCL here: nodes and edges are Eigen.
///
/// Conventions (those of 3DMatch's gt.log and Open3D's PoseGraph):
///  - node k holds T_k, which maps fragment k into the frame of the reference node: p_ref = T_k p_k;
///  - edge (i, j) holds T_ij, which maps fragment j into fragment i: p_i = T_ij p_j, so that a
///    consistent graph has T_j = T_i T_ij.
///  - an edge's information matrix is over the twist (omega, t) of a small motion applied in the
///    frame of fragment i, summed over the correspondences of the aligned fragments (see
///    informationFromPoints()); its (5, 5) entry is therefore the number of correspondences.

#include <Eigen/Core>

#include <cstddef>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace multiway {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// @brief One relative-pose measurement between two fragments.
struct PoseGraphEdge {
  int i = 0;                                               ///< the fragment the measurement maps into
  int j = 0;                                               ///< the fragment it maps from
  Eigen::Matrix4d transform = Eigen::Matrix4d::Identity(); ///< T_ij: p_i = T_ij p_j
  Matrix6d information = Matrix6d::Identity();             ///< sum of G^T G over correspondences
  /// Loop closures and other registrations that may be wrong get a line process; edges the
  /// caller vouches for (odometry from a tracker) are plain least squares and never pruned.
  bool uncertain = true;
  /// Out: line-process value in [0, 1] after optimisation (1 for certain edges); 0 for pruned ones.
  double line_process = 1.0;
  bool kept = true; ///< out: false when the optimiser pruned the edge
};

/// @brief Fragments (nodes) and measurements (edges).
struct PoseGraph {
  std::vector<Eigen::Matrix4d> nodes; ///< T_k, also the initial guess of the optimisation
  std::vector<PoseGraphEdge> edges;
};

/// @brief How the graph is optimised.
struct PoseGraphOptions {
  /// Line processes on the uncertain edges (robust); false gives plain least squares over every
  /// edge (the non-robust baseline of the benchmark).
  bool robust = true;
  /// Correspondence distance of the information matrices (metres): an uncertain edge whose
  /// fragments move apart by about this much on average (RMS) weighs as much as it costs, which
  /// is where its line process falls to 1/4 (Choi et al.: mu = distance^2 per correspondence).
  double max_correspondence_distance = 0.075;
  /// Choi et al. / Open3D: the cost of turning an uncertain edge off is this many times
  /// mu = distance^2 x the mean correspondence count of the edges (Open3D's default: 1).
  double preference_loop_closure = 1.0;
  /// Uncertain edges whose line process ends below this are pruned, and the graph is solved
  /// again without them (Open3D's default: 0.25).
  double edge_prune_threshold = 0.25;
  /// Graduated non-convexity: the robust kernel starts wide (nearly least squares) and narrows
  /// by `gnc_factor` per step until it reaches mu. Off (default): the kernel is at mu from the
  /// start, from the initial poses (Open3D's way). Measured on 4 synthetic sequences (benchmarks/README.md):
  /// from the spanning tree of the best registrations the direct kernel is better, because the
  /// wide start first averages in the wrong edges and leaves the good guess (ATE 0.039 vs 1.21 m
  /// and 0.045 vs 0.38 m on the two rooms where they differ).
  bool graduated_non_convexity = false;
  double gnc_factor = 1.4;
  int reference_node = 0;   ///< held fixed; the other poses are expressed in its frame
  int max_iterations = 100; ///< Ceres iterations per solve
  int threads = 1;          ///< Ceres threads
};

/// @brief What the optimisation did.
struct PoseGraphSummary {
  bool success = false;
  std::string message;
  int pruned_edges = 0;
  int solves = 0;              ///< Ceres solves (GNC steps + the final one)
  double initial_cost = 0.0;   ///< of the first solve
  double final_cost = 0.0;     ///< of the last solve
  std::vector<char> connected; ///< per node: reachable from the reference through kept edges
  double seconds = 0.0;
};

/// @brief Information matrix of an edge from correspondences of aligned fragments: for every
/// point p (in the frame of fragment i) that has a partner in the other fragment, G = [-[p]x | I]
/// and the sum of G^T G (Choi et al. 2015, eq. 9; Open3D's GetInformationMatrixFromPointClouds).
Matrix6d informationFromPoints(const std::vector<Eigen::Vector3d>& points_in_i);

/// @brief Residual of an edge under the poses: the twist delta of T_i^{-1} T_j T_ij^{-1} (small-
/// angle: omega = 2 vec(q)), and the squared mean displacement delta^T (Lambda / n) delta of its
/// correspondences (metres^2), with n = Lambda(5, 5).
double edgeSquaredDisplacement(const PoseGraphEdge& edge, const Eigen::Matrix4d& T_i, const Eigen::Matrix4d& T_j);

/// @brief Nodes reachable from `reference` through the edges with kept == true.
std::vector<char> reachableNodes(const PoseGraph& graph, int reference);

/// @brief Initial poses from a maximum spanning tree of the edges by `edge_score` (one per edge,
/// higher is better; edges with a negative score are not used), chained from the reference node.
/// Nodes the tree does not reach keep their pose and are flagged false in `reached`.
void initialisePosesFromSpanningTree(PoseGraph& graph, const std::vector<double>& edge_score, int reference,
                                     std::vector<char>* reached = nullptr);

/// @brief Optimises the node poses in place (the reference node stays fixed) and fills each
/// edge's line_process and kept. Nodes not reachable from the reference through the edges are
/// left as they are and flagged in PoseGraphSummary::connected.
PoseGraphSummary optimizePoseGraph(PoseGraph& graph, const PoseGraphOptions& options = PoseGraphOptions());

} // namespace multiway
} // namespace pcl_dgr

PCL_DGR_API_END
