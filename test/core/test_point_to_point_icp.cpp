#include "core_test_utils.h"
#include "test_support.h"

#include <pcl_dgr/core/point_to_point_icp.h>
#include <pcl_dgr/core/radius_grid.h>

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
  }
  CHECK(grid.nearest(Eigen::Vector3d(1e6, -3e5, 2e4)) == (with_far_outlier ? 2000 : -1));
  CHECK(grid.nearest(Eigen::Vector3d(std::nan(""), 0, 0)) == -1);
  CHECK_THROWS(RadiusGrid(pts, 0.0));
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
  // No target in reach: reported, transform untouched.
  const Eigen::Matrix3Xd far = source.array() + 10.0;
  const IcpResult none = pointToPointIcp(far, target, RigidTransform{}, o);
  CHECK_FALSE(none.ok);
  CHECK(none.transform.matrix().isIdentity());
}
