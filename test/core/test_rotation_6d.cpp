#include "core_test_utils.h"
#include "test_support.h"

#include <pcl_dgr/core/rotation_6d.h>

using namespace pcl_dgr::core;

TEST_CASE("6D rotation representation round-trips", "[rotation6d]")
{
  CounterRng rng(5, 0);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Matrix3d R = pcl_dgr_test::rotationAbout(pcl_dgr_test::randomUnitVector(rng), M_PI * rng.uniform());
    const Eigen::Matrix3d back = rotationFrom6D(rotationTo6D(R));
    CHECK((back - R).norm() < 1e-12);
  }
}

TEST_CASE("6D to rotation always gives a proper rotation", "[rotation6d]")
{
  CounterRng rng(6, 0);
  for (int i = 0; i < 100; ++i) {
    Vector6d a;
    for (int k = 0; k < 6; ++k)
      a[k] = 4 * rng.uniform() - 2;
    const Eigen::Matrix3d R = rotationFrom6D(a);
    CHECK((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    CHECK(R.determinant() == Approx(1.0).margin(1e-12));
    CHECK((R.col(0) - a.head<3>().normalized()).norm() < 1e-12); // first column is a1 normalised
  }
}

TEST_CASE("6D rotation backward matches finite differences", "[rotation6d][gradient]")
{
  CounterRng rng(8, 0);
  for (int trial = 0; trial < 10; ++trial) {
    Vector6d a;
    for (int k = 0; k < 6; ++k)
      a[k] = 3 * rng.uniform() - 1.5;
    const Eigen::Matrix3d G = Eigen::Matrix3d::Random();
    auto loss = [&](const Vector6d& v) { return (G.array() * rotationFrom6D(v).array()).sum(); };
    const Vector6d analytic = rotationFrom6DBackward(a, G);
    const double h = 1e-6; // central differences in double: error ~1e-10, tolerance 1e-6
    for (int k = 0; k < 6; ++k) {
      Vector6d p = a, m = a;
      p[k] += h;
      m[k] -= h;
      CHECK(analytic[k] == Approx((loss(p) - loss(m)) / (2 * h)).epsilon(1e-6).margin(1e-8));
    }
  }
}
