// Fine voxels: the pose is found at the shipped network's voxel size and refined by ICP at the
// caller's (DGRParameters::front_end.coarse_to_fine), on real scans moved before voxels and features.
#include "registration_test_utils.h"

#include <pcl_dgr/core/radius_grid.h>
#include <pcl_dgr/core/rigid_transform.h>
#include <pcl_dgr/registration/dgr_registration.h>

#include <pcl/common/transforms.h>

using pcl_dgr::core::RegistrationPath;
using namespace pcl_dgr_test;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

Eigen::Matrix3Xd voxelPoints(const Cloud& cloud, double voxel)
{
  const pcl::Indices keep = pcl_dgr::frontend::voxelDownsampleIndices(cloud, voxel);
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(keep.size()));
  for (std::size_t k = 0; k < keep.size(); ++k)
    m.col(static_cast<Eigen::Index>(k)) = cloud[keep[k]].getVector3fMap().cast<double>();
  return m;
}

// Share of the source voxels with a target voxel within `distance` under T: what a finer pose must raise.
double fitness(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const Eigen::Matrix4d& T,
               double distance)
{
  const pcl_dgr::core::RadiusGrid grid(target, distance);
  const auto pose = pcl_dgr::core::RigidTransform::fromMatrix(T);
  int hits = 0;
  for (Eigen::Index i = 0; i < source.cols(); ++i)
    hits += grid.nearest(pose.apply(source.col(i))) >= 0 ? 1 : 0;
  return static_cast<double>(hits) / static_cast<double>(source.cols());
}

} // namespace

TEST_CASE("At fine voxels the pose is found at the network's voxel size and refined at the caller's",
          "[integration][3dmatch][coarse-to-fine]")
{
  const double fine = 0.0125;
  const auto pairs = pairList("3dmatch/pairs.txt");
  REQUIRE(pairs.size() >= 2);
  for (std::size_t p = 0; p < 2; ++p) {
    const Eigen::Matrix4d M = randomMotion(2000 + p, 3.0);
    auto source = pcl::make_shared<Cloud>();
    pcl::transformPointCloud(*rawCloud(pairs[p].source_path), *source, M.cast<float>());
    const Cloud::Ptr& target = rawCloud(pairs[p].target_path);

    pcl::DGRRegistration<pcl::PointXYZ> dgr(pcl_dgr::DGRParameters::forVoxelSize(fine));
    dgr.setInputSource(source);
    dgr.setInputTarget(target);
    Cloud aligned;
    dgr.align(aligned);
    const pcl_dgr::DGRResult& r = dgr.getResult();
    const Eigen::Matrix4d estimate = r.transformation * M;
    INFO(pairs[p].name << ": " << r.message << "; RE " << rotationErrorDeg(estimate, pairs[p].ground_truth)
                       << " deg, TE " << translationError(estimate, pairs[p].ground_truth) << " m");
    CHECK(r.global_voxel_size == 0.05);
    CHECK(r.path != RegistrationPath::None);
    CHECK(r.message.find("coarse_to_fine") != std::string::npos);
    CHECK(r.num_source_points == pcl_dgr::frontend::voxelDownsampleIndices(*source, fine).size());
    CHECK(r.num_target_points == pcl_dgr::frontend::voxelDownsampleIndices(*target, fine).size());
    CHECK(dgr.hasConverged());
    CHECK(rotationErrorDeg(estimate, pairs[p].ground_truth) < 3.0);
    CHECK(translationError(estimate, pairs[p].ground_truth) < 0.08);

    // The same registration at the network's own voxel size: the refined pose must fit the fine
    // voxels better than the coarse one does.
    pcl::DGRRegistration<pcl::PointXYZ> coarse(pcl_dgr::DGRParameters::forVoxelSize(0.05));
    coarse.setInputSource(source);
    coarse.setInputTarget(target);
    coarse.align(aligned);
    const Eigen::Matrix3Xd src_fine = voxelPoints(*source, fine), tgt_fine = voxelPoints(*target, fine);
    const double refined = fitness(src_fine, tgt_fine, r.transformation, fine);
    const double unrefined = fitness(src_fine, tgt_fine, coarse.getResult().transformation, fine);
    INFO("fine-voxel fitness within " << fine << " m: refined " << refined << ", coarse pose " << unrefined);
    CHECK(refined > unrefined + 0.01);
  }
}

TEST_CASE("The caller's voxel is kept when the coarse clouds are too small or coarse_to_fine is off",
          "[integration][3dmatch][coarse-to-fine]")
{
  const auto pairs = pairList("3dmatch/pairs.txt");
  REQUIRE_FALSE(pairs.empty());
  // At 1 cm a room spans more voxels than the network is used on (about 180).
  pcl_dgr::DGRParameters params = pcl_dgr::DGRParameters::forVoxelSize(0.01);
  const bool off = GENERATE(false, true);
  if (off)
    params.front_end.coarse_to_fine = false;
  else
    params.front_end.coarse_min_points = 1000000; // more voxels than either cloud has at 5 cm
  pcl::DGRRegistration<pcl::PointXYZ> dgr(params);
  dgr.setInputSource(rawCloud(pairs[0].source_path));
  dgr.setInputTarget(rawCloud(pairs[0].target_path));
  Cloud aligned;
  dgr.align(aligned);
  const pcl_dgr::DGRResult& r = dgr.getResult();
  INFO(r.message);
  CHECK(r.global_voxel_size == 0.01);
  CHECK(r.voxels_across > params.weighting.network_max_voxels_across);
  CHECK(r.message.find("not on clouds") != std::string::npos);
  CHECK(r.path == RegistrationPath::Safeguard);
}

TEST_CASE("A LiDAR scan and its voxelised copy span the same voxels, so the network weighs both",
          "[integration][lidar]")
{
  // A spinning LiDAR's points crowd near the sensor: their median radius is about half that of
  // the scan's voxels. The network's gate counts the voxels it sees, so a caller who voxelised
  // the scans first gets the same decision as one who hands over the raw scans.
  const auto pair = pairList("small_gicp_hdl32/pairs.txt").front();
  const auto source = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pair.source_path);
  const auto target = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pair.target_path);
  pcl::DGRRegistration<pcl::PointXYZ> raw;
  raw.setInputSource(source);
  raw.setInputTarget(target);
  Cloud aligned;
  raw.align(aligned);
  const pcl_dgr::DGRResult& a = raw.getResult();
  INFO(a.message);
  const double voxel = a.voxel_size;
  REQUIRE(voxel > 0.05);
  const auto voxelised = [&](const Cloud& c) {
    return pcl::make_shared<Cloud>(c, pcl_dgr::frontend::voxelDownsampleIndices(c, voxel));
  };
  // At the same voxel: the voxelised copy's automatic voxel is coarser (its median radius is the
  // larger one), and coarse to fine would find its pose there.
  pcl_dgr::DGRParameters same = pcl_dgr::DGRParameters::forVoxelSize(voxel);
  same.front_end.coarse_to_fine = false;
  pcl::DGRRegistration<pcl::PointXYZ> pre(same);
  pre.setInputSource(voxelised(*source));
  pre.setInputTarget(voxelised(*target));
  pre.align(aligned);
  const pcl_dgr::DGRResult& b = pre.getResult();
  INFO(b.message);
  CHECK(b.voxels_across == Approx(a.voxels_across).epsilon(0.05));
  for (const pcl_dgr::DGRResult* r : {&a, &b}) {
    CHECK(r->weights.size() == r->correspondences.size());
    CHECK(rotationErrorDeg(r->transformation, pair.ground_truth) < 5.0);
    CHECK(translationError(r->transformation, pair.ground_truth) < 0.6);
  }
}
