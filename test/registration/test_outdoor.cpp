// The outdoor preset on the real Velodyne pair (KITTI protocol: RE < 5 deg, TE < 0.6 m).
#include "registration_test_utils.h"

#include <pcl_dgr/registration/dgr_registration.h>

using namespace pcl_dgr_test;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

TEST_CASE("The outdoor preset registers the real HDL-32E pair moved before its features, and vouches for it",
          "[integration][lidar]")
{
  const auto pair = pairList("small_gicp_hdl32/pairs.txt").front();
  const auto target = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pair.target_path);
  for (const std::uint64_t seed : {1u, 2u}) {
    const Eigen::Matrix4d motion = randomMotion(seed, 20.0); // the scan arrives in any frame
    const auto source = moved(*pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pair.source_path), motion);
    pcl::DGRRegistration<pcl::PointXYZ> dgr(pcl_dgr::DGRParameters::outdoor());
    dgr.setInputSource(source);
    dgr.setInputTarget(target);
    Cloud aligned;
    dgr.align(aligned);
    const pcl_dgr::DGRResult& r = dgr.getResult();
    INFO("seed " << seed << ": " << r.message);
    const Eigen::Matrix4d truth = pair.ground_truth * motion.inverse();
    CHECK(rotationErrorDeg(r.transformation, truth) < 5.0);
    CHECK(translationError(r.transformation, truth) < 0.6);
    CHECK(dgr.hasConverged());
    // The ground was kept out of matching (its own stage), not out of the clouds.
    CHECK(r.timings.get("dominant_plane") > 0.0);
  }
}
