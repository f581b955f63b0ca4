#include "core_test_utils.h"
#include "test_support.h"

#include <pcl_dgr/core/point_to_point_icp.h>
#include <pcl_dgr/core/radius_grid.h>

#include <array>
#include <set>

using namespace pcl_dgr::core;

TEST_CASE("radius grid finds the exact nearest neighbour within the radius", "[icp]")
{
  // Dense cell index (a compact cloud) and hash index (a far outlier makes the box huge); both
  // against brute force, with duplicated points to exercise the lower-index tie rule.
  const bool with_far_outlier = GENERATE(false, true);
  CounterRng rng(51, 0);
  Eigen::Matrix3Xd pts(3, 2001);
  for (int i = 0; i < 2000; ++i)
    pts.col(i) << rng.uniform(), rng.uniform(), rng.uniform();
  for (int i = 1000; i < 1100; ++i)
    pts.col(i) = pts.col(i - 1000); // exact duplicates: the lower index must win
  pts.col(2000) = with_far_outlier ? Eigen::Vector3d(1e6, -3e5, 2e4) : Eigen::Vector3d(0.5, 0.5, 0.5);
  const RadiusGrid grid(pts, 0.05);
  for (int q = 0; q < 600; ++q) {
    const Eigen::Vector3d query =
        q < 100 ? Eigen::Vector3d(pts.col(q)) : Eigen::Vector3d(rng.uniform(), rng.uniform(), rng.uniform());
    Eigen::Index best;
    const double d2 = (pts.colwise() - query).colwise().squaredNorm().minCoeff(&best);
    double got_d2 = -1.0;
    const int got = grid.nearest(query, &got_d2);
    if (d2 < 0.05 * 0.05) {
      CHECK(got == best);
      CHECK(got_d2 == Approx(d2));
    } else {
      CHECK(got == -1);
    }
    // A known point bounds the search and must not change the answer, wherever it lies: the
    // answer itself, its duplicate (a tie), a neighbour, a random point, none, an invalid index.
    RadiusGrid::Cursor cursor;
    const int near = static_cast<int>(rng.uniform() * 2001) % 2001;
    for (const int known : {got, got >= 0 && got < 100 ? got + 1000 : got, static_cast<int>(best), near, -1, 5000}) {
      double hinted_d2 = -1.0;
      CHECK(grid.nearest(query, known, cursor, &hinted_d2) == got);
      if (got >= 0)
        CHECK(hinted_d2 == got_d2);
    }
  }
  // Cell order (counting sort on the dense index, comparison sort on blocks): a permutation, cell
  // by cell, queries beyond the grid and then non-finite ones last.
  Eigen::Matrix3Xd queries = pts.leftCols(300);
  queries.col(5) << std::nan(""), 0.0, 0.0;
  queries.col(6) << -50.0, 0.0, 0.0;
  const std::vector<int> order = grid.cellOrder(queries);
  REQUIRE(order.size() == 300);
  CHECK(std::set<int>(order.begin(), order.end()).size() == 300);
  CHECK(order.back() == 5);
  if (!with_far_outlier)
    CHECK(order[298] == 6);
  auto cellOf = [](const Eigen::Vector3d& p) {
    return std::array<long, 3>{long(std::floor(p.x() / 0.05)), long(std::floor(p.y() / 0.05)),
                               long(std::floor(p.z() / 0.05))};
  };
  std::set<std::array<long, 3>> finished;
  for (std::size_t k = 0; k + 2 < order.size(); ++k) {
    const auto cell = cellOf(queries.col(order[k]));
    const auto next = cellOf(queries.col(order[k + 1]));
    if (next != cell) {
      CHECK(finished.count(cell) == 0); // each cell's queries are contiguous
      finished.insert(cell);
    }
  }
  CHECK(grid.nearest(Eigen::Vector3d(1e6, -3e5, 2e4)) == (with_far_outlier ? 2000 : -1));
  CHECK(grid.nearest(Eigen::Vector3d(std::nan(""), 0, 0)) == -1);
  CHECK_THROWS(RadiusGrid(pts, 0.0));
}

TEST_CASE("radius grid in blocks and through a cursor gives the brute-force answers", "[icp]")
{
  // A thin shell 4 m across with negative coordinates and a 1 cm radius: far more cells than a
  // dense index may hold, so cells are found through blocks (cells / 4 rounded down, on both sides
  // of 0). The queries go through one cursor in cell order and, as a control, one by one.
  CounterRng rng(57, 0);
  const int n = 20000;
  Eigen::Matrix3Xd pts(3, n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
    pts.col(i) = 2.0 * d.normalized() + Eigen::Vector3d(-0.7, 0.3, -0.01);
  }
  for (int i = 100; i < 200; ++i)
    pts.col(i) = pts.col(i - 100); // ties: the lower index
  const double radius = 0.01;
  const RadiusGrid grid(pts, radius);
  Eigen::Matrix3Xd queries(3, 3000);
  for (int q = 0; q < queries.cols(); ++q)
    queries.col(q) =
        pts.col(q % n) + 0.01 * Eigen::Vector3d(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
  queries.col(7) << std::nan(""), 0.0, 0.0;
  RadiusGrid::Cursor cursor;
  const std::vector<int> order = grid.cellOrder(queries);
  REQUIRE(order.size() == static_cast<std::size_t>(queries.cols()));
  CHECK(order.back() == 7); // non-finite last
  int found = 0;
  for (const int q : order) {
    const Eigen::Vector3d query = queries.col(q);
    double d2 = -1.0, single_d2 = -1.0;
    const int got = grid.nearest(query, cursor, &d2);
    CHECK(grid.nearest(query, &single_d2) == got);
    // As ICP calls it: the answer for a nearby query (the same point last iteration) as the hint.
    const int previous = grid.nearest(query + Eigen::Vector3d(0.003, -0.002, 0.001), cursor);
    double hinted_d2 = -1.0;
    CHECK(grid.nearest(query, previous, cursor, &hinted_d2) == got);
    if (got >= 0)
      CHECK(hinted_d2 == d2);
    if (!query.allFinite()) {
      CHECK(got == -1);
      continue;
    }
    Eigen::Index best;
    const double truth = (pts.colwise() - query).colwise().squaredNorm().minCoeff(&best);
    if (truth < radius * radius) {
      CHECK(got == best);
      CHECK(d2 == Approx(truth));
      ++found;
    } else {
      CHECK(got == -1);
    }
  }
  CHECK(found > 1000);
}

TEST_CASE("point-to-point ICP closes a small misalignment", "[icp]")
{
  // Points scattered through a 0.6 m cube (no sliding directions, no lattice aliasing).
  CounterRng rng(53, 0);
  Eigen::Matrix3Xd target(3, 6000);
  for (int i = 0; i < 6000; ++i)
    target.col(i) << 0.6 * rng.uniform(), 0.6 * rng.uniform(), 0.6 * rng.uniform();
  RigidTransform truth;
  truth.rotation = pcl_dgr_test::rotationAbout(Eigen::Vector3d(1, 1, 0), 0.03);
  truth.translation << 0.01, -0.008, 0.005;
  // source = truth^-1 (target), so that truth maps source onto target.
  const Eigen::Matrix3Xd source = truth.rotation.transpose() * (target.colwise() - truth.translation);
  IcpOptions o;
  o.max_correspondence_distance = 0.05;
  o.max_iterations = 100;
  const IcpResult r = pointToPointIcp(source, target, RigidTransform{}, o);
  REQUIRE(r.ok);
  CHECK(r.iterations > 1);
  CHECK(rotationErrorDeg(r.transform.rotation, truth.rotation) < 0.05);
  CHECK(translationError(r.transform.translation, truth.translation) < 1e-3);
  CHECK(r.fitness > 0.95);
  // A motion bound stops it sooner, near the same pose.
  IcpOptions bounded = o;
  bounded.min_point_motion = 1e-4;
  const IcpResult b = pointToPointIcp(source, target, RigidTransform{}, bounded);
  REQUIRE(b.ok);
  CHECK(b.iterations < r.iterations);
  CHECK(translationError(b.transform.translation, truth.translation) < 2e-3);
  // No target in reach: reported, transform untouched.
  const Eigen::Matrix3Xd far = source.array() + 10.0;
  const IcpResult none = pointToPointIcp(far, target, RigidTransform{}, o);
  CHECK_FALSE(none.ok);
  CHECK(none.transform.matrix().isIdentity());
}
