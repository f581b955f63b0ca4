#include "core_test_utils.h"
#include "test_support.h"

#include <pcl_dgr/core/point_to_point_icp.h>
#include <pcl_dgr/core/radius_grid.h>

using namespace pcl_dgr::core;

TEST_CASE("radius grid finds the exact nearest neighbour within the radius", "[icp]")
{
  CounterRng rng(51, 0);
  Eigen::Matrix3Xd pts(3, 2000);
  for (int i = 0; i < 2000; ++i)
    pts.col(i) << rng.uniform(), rng.uniform(), rng.uniform();
  const RadiusGrid grid(pts, 0.05);
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector3d query(rng.uniform(), rng.uniform(), rng.uniform());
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
