#pragma once
// Synthetic correspondence problems for the core tests.
#include <pcl_dgr/core/random.h>
#include <pcl_dgr/core/rigid_transform.h>

#include <Eigen/Geometry>

#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_dgr_test {

/// f() run with `threads` OpenMP threads, the previous setting restored after.
template <typename F>
auto withThreads(int threads, F&& f)
{
#ifdef _OPENMP
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  struct Restore {
    int saved;
    ~Restore() { omp_set_num_threads(saved); }
  } restore{saved};
#else
  (void)threads;
#endif
  return f();
}

inline Eigen::Vector3d randomUnitVector(pcl_dgr::core::CounterRng& rng)
{
  Eigen::Vector3d v;
  do {
    v << 2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1;
  } while (v.squaredNorm() > 1.0 || v.squaredNorm() < 1e-6);
  return v.normalized();
}

inline Eigen::Matrix3d rotationAbout(const Eigen::Vector3d& axis, double angle_rad)
{
  return Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
}

inline pcl_dgr::core::RigidTransform randomTransform(pcl_dgr::core::CounterRng& rng, double max_angle_rad,
                                                     double max_translation)
{
  pcl_dgr::core::RigidTransform T;
  T.rotation = rotationAbout(randomUnitVector(rng), max_angle_rad * rng.uniform());
  T.translation = max_translation * randomUnitVector(rng) * rng.uniform();
  return T;
}

using pcl_dgr::core::gaussian;

struct Problem {
  Eigen::Matrix3Xd source, target;
  Eigen::VectorXi inlier; // 1 for inliers
};

/// Points in a box of side `extent`, moved by T with Gaussian noise; a fraction of targets replaced
/// by uniform outliers.
inline Problem makeProblem(int n, const pcl_dgr::core::RigidTransform& T, double noise, double outlier_ratio,
                           std::uint64_t seed, double extent = 2.0)
{
  pcl_dgr::core::CounterRng rng(seed, 1);
  Problem p;
  p.source.resize(3, n);
  p.target.resize(3, n);
  p.inlier.resize(n);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d x(extent * rng.uniform(), extent * rng.uniform(), extent * rng.uniform());
    p.source.col(i) = x;
    const bool outlier = rng.uniform() < outlier_ratio;
    p.inlier[i] = outlier ? 0 : 1;
    if (outlier)
      p.target.col(i) =
          T.apply(Eigen::Vector3d(extent * rng.uniform(), extent * rng.uniform(), extent * rng.uniform()));
    else
      p.target.col(i) = T.apply(x) + noise * Eigen::Vector3d(gaussian(rng), gaussian(rng), gaussian(rng));
  }
  return p;
}

} // namespace pcl_dgr_test
