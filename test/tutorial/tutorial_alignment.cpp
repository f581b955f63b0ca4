// The calls of PCL's tutorial "Robust pose estimation of rigid objects" with the aligner class
// chosen at compile time: -DTUTORIAL_ALIGNER=pcl::SampleConsensusPrerejective or
// -DTUTORIAL_ALIGNER=pcl::DGRRegistration (nothing else differs between the two builds). It loads
// chef.pcd and rs1.pcd, prepares them as the tutorial does (5 mm voxel grid, scene normals at 1 cm,
// FPFH at 2.5 cm), aligns with the tutorial's settings, checks that it converged and prints the
// pose's distance to the reference in pairs.txt (rotation, and translation at the object's centroid).
//
// Usage: tutorial_alignment DATA_DIR [--default-registration] [--check-pose]
//   --default-registration  instead, a default-constructed aligner used through a
//                           pcl::Registration<PointNT, PointNT>& on the clouds as read (no voxel
//                           grid, no features, no setter): what a user swapping the class gets.
//   --check-pose            also require the pose within 5 deg and 1 cm of the reference
//   --pose-only             require the pose but not convergence: without the tutorial's inlier
//                           fraction the calibrated confidence decides hasConverged(), and on this
//                           object in clutter (6 % inlier ratio, 39 % of the object's voxels on the
//                           scene) it stays below min_confidence: a right pose not trusted
// Exit status: 0 converged (and right), 1 not converged or wrong, 2 usage or data error.
#include <pcl/common/centroid.h>
#include <pcl/common/time.h>
#include <pcl/console/print.h>
#include <pcl/features/fpfh_omp.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <pcl/registration/registration.h>

#ifndef TUTORIAL_ALIGNER
#error "define TUTORIAL_ALIGNER as pcl::SampleConsensusPrerejective or pcl::DGRRegistration"
#endif
#define TUTORIAL_STRINGIFY2(x) #x
#define TUTORIAL_STRINGIFY(x) TUTORIAL_STRINGIFY2(x)
#include <pcl/registration/sample_consensus_prerejective.h>
#if __has_include(<pcl_dgr/registration/dgr_registration.h>)
#include <pcl_dgr/registration/dgr_registration.h>
#endif

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

using PointNT = pcl::PointNormal;
using PointCloudT = pcl::PointCloud<PointNT>;
using FeatureT = pcl::FPFHSignature33;
using FeatureCloudT = pcl::PointCloud<FeatureT>;

namespace {

bool readReference(const std::string& path, Eigen::Matrix4f& T)
{
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string src, tgt;
    if (!(s >> src >> tgt) || src != "chef.pcd" || tgt != "rs1.pcd")
      continue;
    for (int k = 0; k < 16; ++k)
      if (!(s >> T(k / 4, k % 4)))
        return false;
    return true;
  }
  return false;
}

} // namespace

int main(int argc, char** argv)
{
  bool default_registration = false, check_pose = false, pose_only = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--default-registration")
      default_registration = true;
    else if (a == "--check-pose")
      check_pose = true;
    else if (a == "--pose-only")
      check_pose = pose_only = true;
    else
      argc = 0;
  }
  if (argc < 2) {
    std::fprintf(stderr, "usage: tutorial_alignment DATA_DIR [--default-registration] [--check-pose | --pose-only]\n");
    return 2;
  }
  const std::string dir = std::string(argv[1]) + "/pcl_tutorial/";
  Eigen::Matrix4f reference;
  if (!readReference(dir + "pairs.txt", reference)) {
    std::fprintf(stderr, "cannot read the chef/rs1 reference pose from %spairs.txt\n", dir.c_str());
    return 2;
  }

  PointCloudT::Ptr object(new PointCloudT), object_aligned(new PointCloudT), scene(new PointCloudT);
  FeatureCloudT::Ptr object_features(new FeatureCloudT), scene_features(new FeatureCloudT);
  if (pcl::io::loadPCDFile<PointNT>(dir + "chef.pcd", *object) < 0 ||
      pcl::io::loadPCDFile<PointNT>(dir + "rs1.pcd", *scene) < 0) {
    std::fprintf(stderr, "cannot load %schef.pcd / rs1.pcd\n", dir.c_str());
    return 2;
  }
  Eigen::Vector4f centroid;
  pcl::compute3DCentroid(*object, centroid);

  Eigen::Matrix4f transformation = Eigen::Matrix4f::Identity();
  bool converged = false;
  std::size_t inliers = 0;
  double seconds = 0.0;
  const auto start = std::chrono::steady_clock::now();
  if (default_registration) {
    TUTORIAL_ALIGNER<PointNT, PointNT, FeatureT> aligner;
    pcl::Registration<PointNT, PointNT>& registration = aligner;
    registration.setInputSource(object);
    registration.setInputTarget(scene);
    registration.align(*object_aligned);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    converged = registration.hasConverged();
    transformation = registration.getFinalTransformation();
    inliers = aligner.getInliers().size();
  } else {
    const float leaf = 0.005f;
    pcl::VoxelGrid<PointNT> grid;
    grid.setLeafSize(leaf, leaf, leaf);
    grid.setInputCloud(object);
    grid.filter(*object);
    grid.setInputCloud(scene);
    grid.filter(*scene);

    pcl::NormalEstimationOMP<PointNT, PointNT> nest;
    nest.setRadiusSearch(0.01);
    nest.setInputCloud(scene);
    nest.compute(*scene);

    pcl::FPFHEstimationOMP<PointNT, PointNT, FeatureT> fest;
    fest.setRadiusSearch(0.025);
    fest.setInputCloud(object);
    fest.setInputNormals(object);
    fest.compute(*object_features);
    fest.setInputCloud(scene);
    fest.setInputNormals(scene);
    fest.compute(*scene_features);

    TUTORIAL_ALIGNER<PointNT, PointNT, FeatureT> align;
    align.setInputSource(object);
    align.setSourceFeatures(object_features);
    align.setInputTarget(scene);
    align.setTargetFeatures(scene_features);
    align.setMaximumIterations(50000);
    align.setNumberOfSamples(3);
    align.setCorrespondenceRandomness(5);
    align.setSimilarityThreshold(0.9f);
    align.setMaxCorrespondenceDistance(2.5f * leaf);
    align.setInlierFraction(0.25f);
    const auto align_start = std::chrono::steady_clock::now();
    {
      pcl::ScopeTime t("Alignment");
      align.align(*object_aligned);
    }
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - align_start).count();
    converged = align.hasConverged();
    transformation = align.getFinalTransformation();
    inliers = align.getInliers().size();
  }

  const Eigen::Matrix3f dR = transformation.topLeftCorner<3, 3>() * reference.topLeftCorner<3, 3>().transpose();
  const double rotation_error = Eigen::AngleAxisf(dR).angle() * 180.0 / M_PI;
  const Eigen::Vector4f c(centroid.x(), centroid.y(), centroid.z(), 1.0f);
  const double centroid_error = ((transformation * c) - (reference * c)).head<3>().norm();
  std::printf("aligner %s%s: converged %d, rotation error %.2f deg, centroid error %.4f m, inliers %zu/%zu, %.3f s\n",
              TUTORIAL_STRINGIFY(TUTORIAL_ALIGNER),
              default_registration ? " (default, through pcl::Registration&)" : "", converged ? 1 : 0, rotation_error,
              centroid_error, inliers, object->size(), seconds);
  const bool right = !check_pose || (rotation_error < 5.0 && centroid_error < 0.01);
  if ((!converged && !pose_only) || !right) {
    std::printf("FAILED: %s\n", !converged ? "not converged" : "the pose is not the reference's");
    return 1;
  }
  return 0;
}
