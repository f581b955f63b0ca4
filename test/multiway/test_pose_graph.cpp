#include <pcl_dgr/multiway/pose_graph.h>
#include <pcl_dgr/evaluation/trajectory_error.h>

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

namespace mw = pcl_dgr::multiway;

namespace {

Eigen::Matrix4d pose(double yaw, double pitch, const Eigen::Vector3d& t)
{
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  T.topRightCorner<3, 1>() = t;
  return T;
}

Eigen::Matrix4d smallMotion(std::mt19937& rng, double rot_sigma, double trans_sigma)
{
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Vector3d w(g(rng) * rot_sigma, g(rng) * rot_sigma, g(rng) * rot_sigma);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  if (w.norm() > 0)
    T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(g(rng), g(rng), g(rng)) * trans_sigma;
  return T;
}

// Information of a fragment's overlap: 400 points spread over a 2 m box in front of its camera.
mw::Matrix6d boxInformation(std::mt19937& rng)
{
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (int k = 0; k < 400; ++k)
    points.emplace_back(u(rng), u(rng), 2.0 + u(rng));
  return mw::informationFromPoints(points);
}

struct LoopGraph {
  std::vector<Eigen::Matrix4d> truth;
  mw::PoseGraph graph;
  std::vector<int> wrong_edges;
};

// A camera walking twice around a 4 m circle: odometry between neighbours and loop closures
// between the laps, all with 0.3 deg / 1 cm noise, plus `wrong` loop closures that are off by
// tens of degrees and metres (what a symmetric room makes a registration report).
LoopGraph makeLoopGraph(int nodes, int wrong, unsigned seed)
{
  std::mt19937 rng(seed);
  LoopGraph g;
  for (int k = 0; k < nodes; ++k) {
    const double a = 4.0 * M_PI * k / nodes;
    g.truth.push_back(
        pose(a + M_PI / 2, 0.1 * std::sin(3 * a), Eigen::Vector3d(2 * std::cos(a), 2 * std::sin(a), 0.1 * k / nodes)));
  }
  const Eigen::Matrix4d to_first = g.truth[0].inverse();
  for (auto& T : g.truth)
    T = to_first * T;
  auto measure = [&](int i, int j) {
    mw::PoseGraphEdge e;
    e.i = i;
    e.j = j;
    e.transform = g.truth[static_cast<std::size_t>(i)].inverse() * g.truth[static_cast<std::size_t>(j)] *
                  smallMotion(rng, 0.3 * M_PI / 180, 0.01);
    e.information = boxInformation(rng);
    return e;
  };
  for (int k = 0; k + 1 < nodes; ++k)
    g.graph.edges.push_back(measure(k, k + 1));
  for (int k = 0; k + nodes / 2 < nodes; k += 2)
    g.graph.edges.push_back(measure(k, k + nodes / 2));
  std::uniform_int_distribution<int> node(0, nodes - 1);
  for (int w = 0; w < wrong; ++w) {
    mw::PoseGraphEdge e;
    do {
      e.i = node(rng);
      e.j = node(rng);
    } while (std::abs(e.i - e.j) < 3);
    e.transform = pose(1.5 + 0.3 * w, 0.2, Eigen::Vector3d(1.0 + 0.2 * w, -1.5, 0.3));
    e.information = boxInformation(rng);
    g.wrong_edges.push_back(static_cast<int>(g.graph.edges.size()));
    g.graph.edges.push_back(e);
  }
  // Initial guess: the noisy odometry chained, as a tracker would give it.
  g.graph.nodes.assign(static_cast<std::size_t>(nodes), Eigen::Matrix4d::Identity());
  for (int k = 0; k + 1 < nodes; ++k)
    g.graph.nodes[static_cast<std::size_t>(k + 1)] =
        g.graph.nodes[static_cast<std::size_t>(k)] * g.graph.edges[static_cast<std::size_t>(k)].transform;
  return g;
}

} // namespace

TEST_CASE("information matrix: the translation block counts the correspondences", "[multiway]")
{
  std::mt19937 rng(1);
  const mw::Matrix6d info = boxInformation(rng);
  CHECK(info(5, 5) == Approx(400));
  CHECK(info(3, 3) == Approx(400));
  CHECK((info - info.transpose()).norm() < 1e-9);
  // A point displaced by a pure translation t moves by |t|: the mean squared displacement is |t|^2.
  mw::PoseGraphEdge e;
  e.information = info;
  Eigen::Matrix4d Tj = Eigen::Matrix4d::Identity();
  Tj(0, 3) = 0.1;
  CHECK(mw::edgeSquaredDisplacement(e, Eigen::Matrix4d::Identity(), Tj) == Approx(0.01).epsilon(1e-6));
}

TEST_CASE("pose graph: wrong loop closures are pruned and the trajectory stays right", "[multiway]")
{
  LoopGraph g = makeLoopGraph(24, 6, 7);
  mw::PoseGraph robust = g.graph;
  const mw::PoseGraphSummary summary = mw::optimizePoseGraph(robust);
  REQUIRE(summary.success);
  for (int w : g.wrong_edges)
    CHECK_FALSE(robust.edges[static_cast<std::size_t>(w)].kept);
  int correct_pruned = 0;
  for (std::size_t e = 0; e < robust.edges.size(); ++e)
    if (std::find(g.wrong_edges.begin(), g.wrong_edges.end(), static_cast<int>(e)) == g.wrong_edges.end())
      correct_pruned += robust.edges[e].kept ? 0 : 1;
  CHECK(correct_pruned == 0);
  const double ate_robust = pcl_dgr::evaluation::absoluteTrajectoryError(robust.nodes, g.truth).rmse;
  CHECK(ate_robust < 0.03);

  // Graduated non-convexity (from a nearly least-squares kernel) prunes them as well here.
  mw::PoseGraph graduated = g.graph;
  mw::PoseGraphOptions gnc;
  gnc.graduated_non_convexity = true;
  REQUIRE(mw::optimizePoseGraph(graduated, gnc).success);
  for (int w : g.wrong_edges)
    CHECK_FALSE(graduated.edges[static_cast<std::size_t>(w)].kept);
  CHECK(pcl_dgr::evaluation::absoluteTrajectoryError(graduated.nodes, g.truth).rmse < 0.03);

  // The same graph without line processes is pulled apart by the wrong edges: the test above
  // could fail.
  mw::PoseGraph plain = g.graph;
  mw::PoseGraphOptions least_squares;
  least_squares.robust = false;
  mw::optimizePoseGraph(plain, least_squares);
  const double ate_plain = pcl_dgr::evaluation::absoluteTrajectoryError(plain.nodes, g.truth).rmse;
  CHECK(ate_plain > 5 * ate_robust);
  CHECK(ate_plain > 0.1);
}

TEST_CASE("pose graph: the spanning tree of the best edges starts the optimiser near the truth", "[multiway]")
{
  LoopGraph g = makeLoopGraph(16, 3, 11);
  std::vector<double> score(g.graph.edges.size(), 0.9);
  for (int w : g.wrong_edges)
    score[static_cast<std::size_t>(w)] = 0.1; // the registrations' confidence was low
  mw::PoseGraph graph = g.graph;
  for (auto& T : graph.nodes)
    T = Eigen::Matrix4d::Identity();
  std::vector<char> reached;
  mw::initialisePosesFromSpanningTree(graph, score, 0, &reached);
  CHECK(std::count(reached.begin(), reached.end(), 1) == 16);
  CHECK(pcl_dgr::evaluation::absoluteTrajectoryError(graph.nodes, g.truth).rmse < 0.1);
  REQUIRE(mw::optimizePoseGraph(graph).success);
  CHECK(pcl_dgr::evaluation::absoluteTrajectoryError(graph.nodes, g.truth).rmse < 0.03);
}

TEST_CASE("pose graph: a node without edges is reported, not placed", "[multiway]")
{
  LoopGraph g = makeLoopGraph(10, 0, 3);
  g.graph.nodes.push_back(Eigen::Matrix4d::Identity());
  const mw::PoseGraphSummary summary = mw::optimizePoseGraph(g.graph);
  CHECK_FALSE(summary.success);
  REQUIRE(summary.connected.size() == 11);
  CHECK_FALSE(summary.connected[10]);
  CHECK(std::count(summary.connected.begin(), summary.connected.end(), 1) == 10);
  CHECK(summary.message.find("not connected") != std::string::npos);
}

TEST_CASE("pose graph: bad graphs are refused with the reason", "[multiway]")
{
  mw::PoseGraph empty;
  CHECK_THROWS_WITH(mw::optimizePoseGraph(empty), Catch::Contains("no nodes"));
  mw::PoseGraph g;
  g.nodes.assign(2, Eigen::Matrix4d::Identity());
  mw::PoseGraphEdge e;
  e.i = 0;
  e.j = 5;
  g.edges.push_back(e);
  CHECK_THROWS_WITH(mw::optimizePoseGraph(g), Catch::Contains("does not join"));
  g.edges[0].j = 1;
  g.edges[0].information.setZero();
  CHECK_THROWS_WITH(mw::optimizePoseGraph(g), Catch::Contains("no correspondences"));
}

TEST_CASE("trajectory error: a rigidly moved copy has no error, a bent one has", "[multiway]")
{
  LoopGraph g = makeLoopGraph(12, 0, 5);
  std::vector<Eigen::Matrix4d> moved;
  const Eigen::Matrix4d M = pose(0.7, 0.3, Eigen::Vector3d(3, -2, 1));
  for (const auto& T : g.truth)
    moved.push_back(M * T);
  CHECK(pcl_dgr::evaluation::absoluteTrajectoryError(moved, g.truth).rmse < 1e-9);
  moved[5](0, 3) += 0.5;
  const pcl_dgr::evaluation::AbsoluteTrajectoryError ate = pcl_dgr::evaluation::absoluteTrajectoryError(moved, g.truth);
  CHECK(ate.rmse > 0.1);
  CHECK(ate.per_pose[5] == Approx(ate.max));
  const auto [re, te] = pcl_dgr::evaluation::relativePoseError(moved, g.truth, 2, 3);
  CHECK(re < 1e-5); // acos near 1 turns double rounding of the SO(3) projection into ~1e-6 deg
  CHECK(te < 1e-9);
}
