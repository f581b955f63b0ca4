#include <pcl_dgr/multiway/pose_graph.h>

#include <ceres/ceres.h>
#include <ceres/manifold.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <queue>
#include <stdexcept>

namespace pcl_dgr {
namespace multiway {

namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// Twist of the error motion E = T_i^{-1} T_j T_ij^{-1}, in the frame of fragment i. The rotation
/// part is 2 vec(q) of E's unit quaternion (w >= 0): the rotation vector to first order, and
/// bounded for gross errors, so a wrong edge cannot produce an unbounded residual.
template <typename T>
Eigen::Matrix<T, 6, 1> errorTwist(const Eigen::Quaternion<T>& q_i, const Eigen::Matrix<T, 3, 1>& t_i,
                                  const Eigen::Quaternion<T>& q_j, const Eigen::Matrix<T, 3, 1>& t_j,
                                  const Eigen::Quaternion<T>& q_measured_inverse,
                                  const Eigen::Matrix<T, 3, 1>& t_measured)
{
  const Eigen::Quaternion<T> q_rel = q_i.conjugate() * q_j;
  const Eigen::Matrix<T, 3, 1> t_rel = q_i.conjugate() * (t_j - t_i);
  const Eigen::Quaternion<T> q_err = q_rel * q_measured_inverse;
  const Eigen::Matrix<T, 3, 1> t_err = t_rel - q_err * t_measured;
  Eigen::Matrix<T, 6, 1> delta;
  const T sign = q_err.w() < T(0) ? T(-2) : T(2);
  delta.template head<3>() = sign * q_err.vec();
  delta.template tail<3>() = t_err;
  return delta;
}

struct EdgeCost {
  EdgeCost(const Eigen::Matrix4d& T_ij, const Matrix6d& sqrt_information)
      : q_measured_inverse(Eigen::Quaterniond(T_ij.topLeftCorner<3, 3>()).normalized().conjugate()),
        t_measured(T_ij.topRightCorner<3, 1>()), sqrt_information(sqrt_information)
  {}

  template <typename T>
  bool operator()(const T* q_i, const T* t_i, const T* q_j, const T* t_j, T* residual) const
  {
    const Eigen::Map<const Eigen::Quaternion<T>> Qi(q_i), Qj(q_j);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> Ti(t_i), Tj(t_j);
    const Eigen::Matrix<T, 6, 1> delta =
        errorTwist<T>(Qi, Ti, Qj, Tj, q_measured_inverse.template cast<T>(), t_measured.template cast<T>());
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r = sqrt_information.template cast<T>() * delta;
    return true;
  }

  Eigen::Quaterniond q_measured_inverse;
  Eigen::Vector3d t_measured;
  Matrix6d sqrt_information;
};

/// The line process of Choi et al. eliminated in closed form: min_l l s + mu (sqrt(l) - 1)^2 is
/// reached at sqrt(l) = mu / (mu + s) and equals mu s / (mu + s) (Geman-McClure). mu is read
/// through a pointer so that graduated non-convexity can narrow it between solves.
class LineProcessLoss : public ceres::LossFunction {
public:
  explicit LineProcessLoss(const double* mu) : mu_(mu) {}
  void Evaluate(double s, double rho[3]) const override
  {
    const double mu = *mu_, d = mu + s;
    rho[0] = mu * s / d;
    rho[1] = mu * mu / (d * d);
    rho[2] = -2.0 * mu * mu / (d * d * d);
  }

private:
  const double* mu_;
};

double lineProcess(double mu, double s)
{
  const double root = mu / (mu + s);
  return root * root;
}

Matrix6d upperSquareRoot(const Matrix6d& information)
{
  // A planar overlap leaves three directions unconstrained; a tiny ridge keeps the factor defined
  // without changing the constrained directions.
  const double ridge = 1e-9 * std::max(information.trace(), 1e-12);
  const Eigen::LLT<Matrix6d> llt(information + ridge * Matrix6d::Identity());
  if (llt.info() != Eigen::Success)
    throw std::invalid_argument("pose graph: an edge's information matrix is not positive semi-definite");
  return llt.matrixU();
}

struct NodeParameters {
  double q[4]; // x, y, z, w (Eigen's storage order, as EigenQuaternionManifold expects)
  double t[3];
};

NodeParameters toParameters(const Eigen::Matrix4d& T)
{
  NodeParameters p;
  const Eigen::Quaterniond q = Eigen::Quaterniond(T.topLeftCorner<3, 3>()).normalized();
  p.q[0] = q.x();
  p.q[1] = q.y();
  p.q[2] = q.z();
  p.q[3] = q.w();
  for (int a = 0; a < 3; ++a)
    p.t[a] = T(a, 3);
  return p;
}

Eigen::Matrix4d toMatrix(const NodeParameters& p)
{
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::Quaterniond(p.q[3], p.q[0], p.q[1], p.q[2]).normalized().toRotationMatrix();
  for (int a = 0; a < 3; ++a)
    T(a, 3) = p.t[a];
  return T;
}

void validate(const PoseGraph& graph, const PoseGraphOptions& options)
{
  const int n = static_cast<int>(graph.nodes.size());
  if (n == 0)
    throw std::invalid_argument("pose graph: no nodes");
  if (options.reference_node < 0 || options.reference_node >= n)
    throw std::invalid_argument("pose graph: reference node " + std::to_string(options.reference_node) +
                                " is not one of the " + std::to_string(n) + " nodes");
  if (!(options.max_correspondence_distance > 0) || !(options.preference_loop_closure > 0) ||
      !(options.gnc_factor > 1) || options.max_iterations < 1)
    throw std::invalid_argument("pose graph: distance, loop-closure preference, GNC factor (> 1) and iterations "
                                "must be positive");
  for (const Eigen::Matrix4d& T : graph.nodes)
    if (!T.allFinite())
      throw std::invalid_argument("pose graph: a node pose is not finite");
  for (const PoseGraphEdge& e : graph.edges) {
    if (e.i < 0 || e.i >= n || e.j < 0 || e.j >= n || e.i == e.j)
      throw std::invalid_argument("pose graph: edge (" + std::to_string(e.i) + ", " + std::to_string(e.j) +
                                  ") does not join two different nodes");
    if (!e.transform.allFinite() || !e.information.allFinite())
      throw std::invalid_argument("pose graph: edge (" + std::to_string(e.i) + ", " + std::to_string(e.j) +
                                  ") is not finite");
    if (!(e.information(5, 5) > 0))
      throw std::invalid_argument("pose graph: edge (" + std::to_string(e.i) + ", " + std::to_string(e.j) +
                                  ") has no correspondences (information(5, 5) = 0)");
  }
}

} // namespace

Matrix6d informationFromPoints(const std::vector<Eigen::Vector3d>& points_in_i)
{
  Matrix6d information = Matrix6d::Zero();
  for (const Eigen::Vector3d& p : points_in_i) {
    Eigen::Matrix<double, 3, 6> G;
    G << 0, p.z(), -p.y(), 1, 0, 0, //
        -p.z(), 0, p.x(), 0, 1, 0,  //
        p.y(), -p.x(), 0, 0, 0, 1;
    information.noalias() += G.transpose() * G;
  }
  return information;
}

double edgeSquaredDisplacement(const PoseGraphEdge& edge, const Eigen::Matrix4d& T_i, const Eigen::Matrix4d& T_j)
{
  const Eigen::Quaterniond q_i(T_i.topLeftCorner<3, 3>()), q_j(T_j.topLeftCorner<3, 3>());
  const Eigen::Quaterniond q_m(edge.transform.topLeftCorner<3, 3>());
  const Vector6d delta =
      errorTwist<double>(q_i.normalized(), T_i.topRightCorner<3, 1>(), q_j.normalized(), T_j.topRightCorner<3, 1>(),
                         q_m.normalized().conjugate(), edge.transform.topRightCorner<3, 1>());
  const double n = std::max(edge.information(5, 5), 1e-12);
  return delta.dot(edge.information * delta) / n;
}

std::vector<char> reachableNodes(const PoseGraph& graph, int reference)
{
  const std::size_t n = graph.nodes.size();
  std::vector<std::vector<int>> adjacent(n);
  for (const PoseGraphEdge& e : graph.edges)
    if (e.kept) {
      adjacent[static_cast<std::size_t>(e.i)].push_back(e.j);
      adjacent[static_cast<std::size_t>(e.j)].push_back(e.i);
    }
  std::vector<char> reached(n, 0);
  if (reference < 0 || static_cast<std::size_t>(reference) >= n)
    return reached;
  std::queue<int> open;
  open.push(reference);
  reached[static_cast<std::size_t>(reference)] = 1;
  while (!open.empty()) {
    const int k = open.front();
    open.pop();
    for (int m : adjacent[static_cast<std::size_t>(k)])
      if (!reached[static_cast<std::size_t>(m)]) {
        reached[static_cast<std::size_t>(m)] = 1;
        open.push(m);
      }
  }
  return reached;
}

void initialisePosesFromSpanningTree(PoseGraph& graph, const std::vector<double>& edge_score, int reference,
                                     std::vector<char>* reached_out)
{
  if (edge_score.size() != graph.edges.size())
    throw std::invalid_argument("spanning tree: one score per edge is needed");
  const std::size_t n = graph.nodes.size();
  std::vector<char> reached(n, 0);
  if (reference >= 0 && static_cast<std::size_t>(reference) < n) {
    reached[static_cast<std::size_t>(reference)] = 1;
    // Prim's algorithm: always attach the best-scored edge that leaves the tree. O(N E), which is
    // nothing next to the pairwise registrations that made the edges.
    for (;;) {
      int best = -1;
      for (std::size_t e = 0; e < graph.edges.size(); ++e) {
        const PoseGraphEdge& edge = graph.edges[e];
        if (edge_score[e] < 0 || reached[static_cast<std::size_t>(edge.i)] == reached[static_cast<std::size_t>(edge.j)])
          continue;
        if (best < 0 || edge_score[e] > edge_score[static_cast<std::size_t>(best)])
          best = static_cast<int>(e);
      }
      if (best < 0)
        break;
      const PoseGraphEdge& edge = graph.edges[static_cast<std::size_t>(best)];
      if (reached[static_cast<std::size_t>(edge.i)]) {
        graph.nodes[static_cast<std::size_t>(edge.j)] = graph.nodes[static_cast<std::size_t>(edge.i)] * edge.transform;
        reached[static_cast<std::size_t>(edge.j)] = 1;
      } else {
        graph.nodes[static_cast<std::size_t>(edge.i)] =
            graph.nodes[static_cast<std::size_t>(edge.j)] * edge.transform.inverse();
        reached[static_cast<std::size_t>(edge.i)] = 1;
      }
    }
  }
  if (reached_out)
    *reached_out = reached;
}

PoseGraphSummary optimizePoseGraph(PoseGraph& graph, const PoseGraphOptions& options)
{
  const auto start = std::chrono::steady_clock::now();
  validate(graph, options);
  PoseGraphSummary summary;
  const std::size_t n = graph.nodes.size();

  for (PoseGraphEdge& e : graph.edges) {
    e.kept = true;
    e.line_process = 1.0;
  }
  // Only the part of the graph joined to the reference has a defined solution.
  const std::vector<char> joined = reachableNodes(graph, options.reference_node);

  std::vector<NodeParameters> parameters(n);
  for (std::size_t k = 0; k < n; ++k)
    parameters[k] = toParameters(graph.nodes[k]);

  std::vector<Matrix6d> sqrt_information(graph.edges.size());
  double mean_correspondences = 0.0;
  int counted = 0;
  for (std::size_t e = 0; e < graph.edges.size(); ++e) {
    sqrt_information[e] = upperSquareRoot(graph.edges[e].information);
    mean_correspondences += graph.edges[e].information(5, 5);
    ++counted;
  }
  mean_correspondences /= std::max(counted, 1);
  const double mu_final = options.preference_loop_closure * options.max_correspondence_distance *
                          options.max_correspondence_distance * mean_correspondences;

  auto squaredResidual = [&](std::size_t e) {
    const PoseGraphEdge& edge = graph.edges[e];
    return edgeSquaredDisplacement(edge, toMatrix(parameters[static_cast<std::size_t>(edge.i)]),
                                   toMatrix(parameters[static_cast<std::size_t>(edge.j)])) *
           edge.information(5, 5);
  };

  double mu = mu_final;
  auto solve = [&](bool robust) {
    ceres::Problem::Options problem_options;
    problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    LineProcessLoss loss(&mu);
    ceres::EigenQuaternionManifold quaternion;
    for (std::size_t e = 0; e < graph.edges.size(); ++e) {
      const PoseGraphEdge& edge = graph.edges[e];
      if (!edge.kept || !joined[static_cast<std::size_t>(edge.i)])
        continue;
      NodeParameters& pi = parameters[static_cast<std::size_t>(edge.i)];
      NodeParameters& pj = parameters[static_cast<std::size_t>(edge.j)];
      auto* cost =
          new ceres::AutoDiffCostFunction<EdgeCost, 6, 4, 3, 4, 3>(new EdgeCost(edge.transform, sqrt_information[e]));
      problem.AddResidualBlock(cost, robust && edge.uncertain ? &loss : nullptr, pi.q, pi.t, pj.q, pj.t);
    }
    for (std::size_t k = 0; k < n; ++k)
      if (problem.HasParameterBlock(parameters[k].q)) {
        problem.SetManifold(parameters[k].q, &quaternion);
        if (static_cast<int>(k) == options.reference_node) {
          problem.SetParameterBlockConstant(parameters[k].q);
          problem.SetParameterBlockConstant(parameters[k].t);
        }
      }
    if (problem.NumResidualBlocks() == 0)
      return;
    ceres::Solver::Options solver_options;
    solver_options.linear_solver_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
                                                ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)
                                            ? ceres::SPARSE_NORMAL_CHOLESKY
                                            : ceres::DENSE_QR;
    solver_options.max_num_iterations = options.max_iterations;
    solver_options.num_threads = std::max(1, options.threads);
    solver_options.logging_type = ceres::SILENT;
    solver_options.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary ceres_summary;
    ceres::Solve(solver_options, &problem, &ceres_summary);
    if (summary.solves == 0)
      summary.initial_cost = ceres_summary.initial_cost;
    summary.final_cost = ceres_summary.final_cost;
    ++summary.solves;
  };

  if (!options.robust) {
    solve(false);
  } else {
    if (options.graduated_non_convexity) {
      // Start where every edge is still in the kernel's quadratic zone.
      double widest = mu_final;
      for (std::size_t e = 0; e < graph.edges.size(); ++e)
        if (graph.edges[e].uncertain && joined[static_cast<std::size_t>(graph.edges[e].i)])
          widest = std::max(widest, 2.0 * squaredResidual(e));
      mu = widest;
      // At most 60 steps: a very wide start narrows faster instead of taking longer.
      const double steps = std::log(mu / mu_final) / std::log(options.gnc_factor);
      const double factor = steps > 60 ? std::pow(mu / mu_final, 1.0 / 60) : options.gnc_factor;
      while (mu > mu_final * (1 + 1e-9)) {
        solve(true);
        mu = std::max(mu / factor, mu_final);
      }
    }
    mu = mu_final;
    solve(true);
    for (std::size_t e = 0; e < graph.edges.size(); ++e) {
      PoseGraphEdge& edge = graph.edges[e];
      if (!edge.uncertain || !joined[static_cast<std::size_t>(edge.i)])
        continue;
      edge.line_process = lineProcess(mu_final, squaredResidual(e));
      if (edge.line_process < options.edge_prune_threshold) {
        edge.kept = false;
        ++summary.pruned_edges;
      }
    }
    // As Open3D: the graph without the pruned edges is solved once more.
    if (summary.pruned_edges > 0)
      solve(true);
    for (std::size_t e = 0; e < graph.edges.size(); ++e) {
      PoseGraphEdge& edge = graph.edges[e];
      if (edge.kept && edge.uncertain && joined[static_cast<std::size_t>(edge.i)])
        edge.line_process = lineProcess(mu_final, squaredResidual(e));
      if (!edge.kept)
        edge.line_process = 0.0;
    }
  }
  for (std::size_t e = 0; e < graph.edges.size(); ++e)
    if (!joined[static_cast<std::size_t>(graph.edges[e].i)]) {
      graph.edges[e].kept = false;
      graph.edges[e].line_process = 0.0;
    }

  summary.connected = reachableNodes(graph, options.reference_node);
  for (std::size_t k = 0; k < n; ++k)
    if (summary.connected[k])
      graph.nodes[k] = toMatrix(parameters[k]);
  const std::size_t placed =
      static_cast<std::size_t>(std::count(summary.connected.begin(), summary.connected.end(), 1));
  summary.success = placed == n;
  summary.message = summary.success ? "all " + std::to_string(n) + " fragments placed"
                                    : std::to_string(n - placed) + " of " + std::to_string(n) +
                                          " fragments are not connected to the reference fragment";
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

} // namespace multiway
} // namespace pcl_dgr
