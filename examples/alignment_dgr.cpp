// alignment_dgr: PCL's tutorial "Robust pose estimation of rigid objects"
// (doc/tutorials/content/alignment_prerejective.rst) with pcl::DGRRegistration in place of
// pcl::SampleConsensusPrerejective and nothing else changed: PointNormal clouds, a 5 mm VoxelGrid,
// NormalEstimationOMP (r = 1 cm) on the scene, FPFHEstimationOMP (r = 2.5 cm), then the aligner
// with the tutorial's setters. Headless: the tutorial's visualiser is replaced by --save-aligned.
#include "common/cli.h"

#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/registration/dgr_registration.h>

#include <pcl/common/time.h>
#include <pcl/console/print.h>
#include <pcl/features/fpfh_omp.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/filters/filter.h>
#include <pcl/filters/voxel_grid.h>

#include <algorithm>
#include <cmath>
#include <iostream>

using PointNT = pcl::PointNormal;
using PointCloudT = pcl::PointCloud<PointNT>;
using FeatureT = pcl::FPFHSignature33;
using FeatureEstimationT = pcl::FPFHEstimationOMP<PointNT, PointNT, FeatureT>;
using FeatureCloudT = pcl::PointCloud<FeatureT>;

namespace {
const char* kUsage = R"(Usage: alignment_dgr OBJECT SCENE [--save-aligned FILE] [--leaf METRES]

Finds the pose of OBJECT in SCENE as PCL's alignment tutorial does, with DGRRegistration.
Both files are PCD or PLY. The tutorial's data are chef.pcd (object) and rs1.pcd (scene); any
object/scene pair works, e.g. two overlapping Stanford bunny scans.
  --leaf METRES        voxel grid leaf (tutorial: 0.005); every radius scales with it
  --save-aligned FILE  write the object under the estimated pose
  --version            print the version
Exit status: 0 aligned, 3 alignment failed, 1 runtime error, 2 usage error.
)";
} // namespace

int main(int argc, char** argv)
{
  using namespace pcl_dgr_cli;
  return runMain("alignment_dgr", argc, argv, [&]() -> int {
    const Args args(argc, argv, {"help"}, {"save-aligned", "leaf"});
    if (args.has("help")) {
      std::cout << kUsage;
      return kOk;
    }
    if (args.positional().size() != 2)
      throw UsageError("expected OBJECT and SCENE");
    const float leaf = static_cast<float>(args.getDouble("leaf", 0.005));
    if (!(leaf > 0.0f))
      throw UsageError("--leaf must be positive");

    PointCloudT::Ptr object(new PointCloudT), object_aligned(new PointCloudT),
        scene_before_downsampling(new PointCloudT), scene(new PointCloudT);
    FeatureCloudT::Ptr object_features(new FeatureCloudT), scene_features(new FeatureCloudT);

    pcl::console::print_highlight("Loading point clouds...\n");
    pcl_dgr::io::loadPointCloud(args.positional()[0], *object);
    pcl_dgr::io::loadPointCloud(args.positional()[1], *scene_before_downsampling);
    pcl::Indices ignored;
    pcl::removeNaNFromPointCloud(*object, *object, ignored);
    pcl::removeNaNFromPointCloud(*scene_before_downsampling, *scene_before_downsampling, ignored);

    pcl::console::print_highlight("Downsampling...\n");
    pcl::VoxelGrid<PointNT> grid;
    grid.setLeafSize(leaf, leaf, leaf);
    grid.setInputCloud(object);
    grid.filter(*object);
    grid.setInputCloud(scene_before_downsampling);
    grid.filter(*scene);

    const bool object_has_normals = std::any_of(object->begin(), object->end(), [](const PointNT& p) {
      return std::isfinite(p.normal_x) && (p.normal_x != 0.0f || p.normal_y != 0.0f || p.normal_z != 0.0f);
    });

    pcl::console::print_highlight("Estimating scene normals...\n");
    pcl::NormalEstimationOMP<PointNT, PointNT> nest;
    nest.setRadiusSearch(2.0 * leaf);
    nest.setInputCloud(scene);
    nest.compute(*scene);
    if (!object_has_normals) { // chef.pcd has them; a generic object file may not
      nest.setInputCloud(object);
      nest.compute(*object);
    }

    pcl::console::print_highlight("Estimating features...\n");
    FeatureEstimationT fest;
    fest.setRadiusSearch(5.0 * leaf);
    fest.setInputCloud(object);
    fest.setInputNormals(object);
    fest.compute(*object_features);
    fest.setInputCloud(scene);
    fest.setInputNormals(scene);
    fest.compute(*scene_features);

    pcl::console::print_highlight("Starting alignment...\n");
    pcl::DGRRegistration<PointNT, PointNT, FeatureT> align;
    align.setInputSource(object);
    align.setSourceFeatures(object_features);
    align.setInputTarget(scene);
    align.setTargetFeatures(scene_features);
    align.setMaximumIterations(50000);               // safeguard hypotheses, at most
    align.setNumberOfSamples(3);                     // points per hypothesis
    align.setCorrespondenceRandomness(5);            // draw among the 5 nearest features
    align.setSimilarityThreshold(0.9f);              // edge-length prerejection
    align.setMaxCorrespondenceDistance(2.5f * leaf); // inlier threshold
    align.setInlierFraction(0.25f);                  // required inlier fraction
    {
      pcl::ScopeTime t("Alignment");
      align.align(*object_aligned);
    }

    if (!align.hasConverged()) {
      pcl::console::print_error("Alignment failed!\n");
      return kNotConverged;
    }
    const Eigen::Matrix4f transformation = align.getFinalTransformation();
    pcl::console::print_info("    | %6.3f %6.3f %6.3f | \n", transformation(0, 0), transformation(0, 1),
                             transformation(0, 2));
    pcl::console::print_info("R = | %6.3f %6.3f %6.3f | \n", transformation(1, 0), transformation(1, 1),
                             transformation(1, 2));
    pcl::console::print_info("    | %6.3f %6.3f %6.3f | \n", transformation(2, 0), transformation(2, 1),
                             transformation(2, 2));
    pcl::console::print_info("\n");
    pcl::console::print_info("t = < %0.3f, %0.3f, %0.3f >\n", transformation(0, 3), transformation(1, 3),
                             transformation(2, 3));
    pcl::console::print_info("\n");
    pcl::console::print_info("Inliers: %i/%i\n", static_cast<int>(align.getInliers().size()),
                             static_cast<int>(object->size()));
    if (args.has("save-aligned"))
      pcl_dgr::io::savePointCloud(args.get("save-aligned"), *object_aligned);
    return kOk;
  });
}
