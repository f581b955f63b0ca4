// FCGF: the network wrapper, pcl::FCGFEstimation as a pcl::Feature, its 32-d point type in PCL's
// k-d trees, and DGRRegistration on FCGF descriptors.
#include "test_support.h"

#include <pcl_dgr/frontend/fcgf_estimation.h>
#include <pcl_dgr/frontend/fcgf_features.h>
#include <pcl_dgr/frontend/front_end.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/registration/dgr_registration.h>
#include <pcl_dgr/sparse/model_file.h>

#include <pcl/common/transforms.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <limits>

using namespace pcl_dgr::frontend;

namespace {

// A small seeded FCGF-shaped network written to a file: the wrapper's contract, not its training.
FcgfNetwork::Ptr seededNetwork(std::uint64_t seed = 7)
{
  pcl_dgr::sparse::ResUNetConfig c = pcl_dgr::sparse::ResUNetConfig::compact(3, 1, 32, 3);
  c.normalize_output = true;
  pcl_dgr::sparse::ResUNet net(c);
  net.initialize(seed);
  pcl_dgr::sparse::ModelMetadata m;
  m.voxel_size = 0.05;
  const auto path =
      std::filesystem::temp_directory_path() / ("pcl_dgr_test_fcgf_seeded_" + std::to_string(seed) + ".pdgr");
  pcl_dgr::sparse::ModelFile::save(path.string(), net, m);
  return FcgfNetwork::load(path.string());
}

pcl::PointCloud<pcl::PointXYZ>::Ptr redkitchen(int k)
{
  return pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(
      pcl_dgr_test::dataFile("3dmatch/fragments/7-scenes-redkitchen/cloud_bin_" + std::to_string(k) + ".ply"));
}

} // namespace

TEST_CASE("FCGF network: only a 3D network with normalised output and 'ones' input is accepted", "[frontend][fcgf]")
{
  pcl_dgr::sparse::ResUNet inlier(pcl_dgr::sparse::ResUNetConfig::small());
  inlier.initialize(1);
  const auto path = std::filesystem::temp_directory_path() / "pcl_dgr_test_fcgf_wrong.pdgr";
  pcl_dgr::sparse::ModelFile::save(path.string(), inlier, pcl_dgr::sparse::ModelMetadata{});
  CHECK_THROWS_AS(FcgfNetwork::load(path.string()), pcl_dgr::sparse::ModelFileError);
  CHECK_THROWS_AS(FcgfNetwork::load("/nonexistent/model.pdgr"), pcl_dgr::sparse::ModelFileError);
}

TEST_CASE("FCGF network: one unit descriptor per point, shared within a voxel", "[frontend][fcgf]")
{
  const FcgfNetwork::Ptr net = seededNetwork();
  REQUIRE(net->dimensions() == 32);
  const std::vector<Eigen::Vector3f> points = {
      {0.01f, 0.01f, 0.01f}, {0.04f, 0.02f, 0.03f}, {0.3f, 0.1f, 0.0f}, {-0.2f, 0.4f, 0.1f}, {0.5f, -0.1f, 0.2f}};
  const FeatureMatrix d = net->describe(points, 0.05);
  REQUIRE(d.rows() == 5);
  for (Eigen::Index r = 0; r < d.rows(); ++r)
    CHECK(d.row(r).norm() == Approx(1.0).epsilon(1e-4));
  CHECK((d.row(0) - d.row(1)).norm() == 0.0f); // same 5 cm voxel
  CHECK_THROWS_AS(net->describe(points, 0.0), std::invalid_argument);
  std::vector<Eigen::Vector3f> bad = points;
  bad[2].x() = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_AS(net->describe(bad, 0.05), std::invalid_argument);
}

TEST_CASE("The front end describes with the FCGF model it is given and stamps its weights", "[frontend][fcgf]")
{
  const FcgfNetwork::Ptr a = seededNetwork(7), b = seededNetwork(8);
  CHECK(a->checksum() != b->checksum());
  CHECK(a->checksum() == seededNetwork(7)->checksum());

  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (int i = 0; i < 400; ++i)
    cloud->push_back(pcl::PointXYZ(0.01f * static_cast<float>(i % 20), 0.013f * static_cast<float>(i / 20),
                                   0.002f * static_cast<float>(i % 7)));
  FrontEndOptions options;
  options.descriptor = Descriptor::Fcgf;
  options.voxel_size = 0.02;
  options.fcgf = a;
  const FrontEndCloud<pcl::PointXYZ> with_a = prepareCloud<pcl::PointXYZ>(cloud, options);
  const std::string stamp_a = options.signature();
  options.fcgf = b;
  const FrontEndCloud<pcl::PointXYZ> with_b = prepareCloud<pcl::PointXYZ>(cloud, options);
  CHECK(options.signature() != stamp_a);

  std::vector<Eigen::Vector3f> points;
  for (const auto& p : *with_a.voxels)
    points.push_back(p.getVector3fMap());
  REQUIRE(with_a.descriptors.rows() == static_cast<Eigen::Index>(points.size()));
  CHECK((with_a.descriptors - a->describe(points, 0.02)).norm() == 0.0f);
  CHECK((with_b.descriptors - b->describe(points, 0.02)).norm() == 0.0f);
  CHECK((with_a.descriptors - with_b.descriptors).norm() > 0.1f);
}

TEST_CASE("FCGFEstimation is a pcl::Feature: input, search surface, indices, NaN where no voxel", "[frontend][fcgf]")
{
  const auto cloud = redkitchen(0);
  pcl::FCGFEstimation<pcl::PointXYZ> fcgf;
  fcgf.setModel(seededNetwork());
  fcgf.setInputCloud(cloud);
  pcl::PointCloud<pcl::FCGFSignature32> out;
  fcgf.compute(out);
  REQUIRE(out.size() == cloud->size());
  CHECK(out.is_dense);
  for (std::size_t i = 0; i < out.size(); i += 997) {
    double n2 = 0.0;
    for (float v : out[i].histogram)
      n2 += static_cast<double>(v) * v;
    CHECK(std::sqrt(n2) == Approx(1.0).epsilon(1e-4));
  }

  // Query points off the surface's voxels get NaN and a non-dense output; indices are honoured.
  auto queries = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  queries->push_back((*cloud)[10]);
  queries->push_back(pcl::PointXYZ(100.f, 100.f, 100.f));
  queries->push_back((*cloud)[20]);
  fcgf.setInputCloud(queries);
  fcgf.setSearchSurface(cloud);
  auto idx = pcl::make_shared<pcl::Indices>(pcl::Indices{1, 2});
  fcgf.setIndices(idx);
  fcgf.compute(out);
  REQUIRE(out.size() == 2);
  CHECK_FALSE(out.is_dense);
  CHECK(std::isnan(out[0].histogram[0]));
  CHECK(std::isfinite(out[1].histogram[0]));

  // Empty input and a bad voxel are refused, as PCL's features refuse bad input.
  pcl::FCGFEstimation<pcl::PointXYZ> empty;
  empty.setModel(seededNetwork());
  empty.setInputCloud(pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>());
  empty.compute(out);
  CHECK(out.empty());
  pcl::FCGFEstimation<pcl::PointXYZ> bad_voxel;
  bad_voxel.setModel(seededNetwork());
  bad_voxel.setVoxelSize(-1.0);
  bad_voxel.setInputCloud(cloud);
  bad_voxel.compute(out);
  CHECK(out.empty());
}

TEST_CASE("PCL's k-d tree sees all 32 dimensions of FCGFSignature32", "[frontend][fcgf]")
{
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::FCGFSignature32>>(2, 1);
  (*cloud)[1].histogram[31] = 1.0f; // differs from point 0 only in the last dimension
  pcl::KdTreeFLANN<pcl::FCGFSignature32> tree;
  tree.setInputCloud(cloud);
  pcl::FCGFSignature32 query;
  query.histogram[31] = 0.9f;
  pcl::Indices nn(1);
  std::vector<float> d2(1);
  REQUIRE(tree.nearestKSearch(query, 1, nn, d2) == 1);
  CHECK(nn[0] == 1);
  CHECK(d2[0] == Approx(0.01f).epsilon(1e-3));
}

TEST_CASE("DGRRegistration on FCGFSignature32 descriptors registers a moved real fragment", "[frontend][fcgf][real]")
{
  // Descriptors that identify each point (its position in the source's own frame, as a
  // 32-d code), so that the 32-d path is tested end to end without depending on a trained model.
  const auto target = redkitchen(0);
  Eigen::Affine3f motion(Eigen::AngleAxisf(0.9f, Eigen::Vector3f(0.2f, 1.0f, 0.3f).normalized()));
  motion.translation() = Eigen::Vector3f(1.0f, -2.0f, 0.5f);
  auto source = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::transformPointCloud(*target, *source, motion);
  const auto code = [](const pcl::PointXYZ& p) {
    pcl::FCGFSignature32 f;
    for (int k = 0; k < 8; ++k) {
      f.histogram[4 * k + 0] = std::sin(static_cast<float>(k + 1) * p.x);
      f.histogram[4 * k + 1] = std::sin(static_cast<float>(k + 1) * p.y);
      f.histogram[4 * k + 2] = std::sin(static_cast<float>(k + 1) * p.z);
      f.histogram[4 * k + 3] = 0.0f;
    }
    return f;
  };
  auto target_features = pcl::make_shared<pcl::PointCloud<pcl::FCGFSignature32>>();
  auto source_features = pcl::make_shared<pcl::PointCloud<pcl::FCGFSignature32>>();
  for (const auto& p : *target) {
    target_features->push_back(code(p));
    source_features->push_back(code(p)); // the source point i is target point i, moved
  }
  pcl::DGRRegistration<pcl::PointXYZ, pcl::PointXYZ, pcl::FCGFSignature32> dgr;
  dgr.setInputSource(source);
  dgr.setSourceFeatures(source_features);
  dgr.setInputTarget(target);
  dgr.setTargetFeatures(target_features);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  dgr.align(aligned);
  const Eigen::Matrix4d truth = motion.inverse().matrix().cast<double>();
  CHECK(pcl_dgr_test::rotationErrorDeg(dgr.getFinalTransformation().cast<double>(), truth) < 2.0);
  CHECK((dgr.getFinalTransformation().cast<double>().topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm() <
        0.1);
  CHECK(dgr.hasConverged());

  // Without features and with FPFH as the front end's descriptor, the 32-d class says why it cannot run.
  pcl::DGRRegistration<pcl::PointXYZ, pcl::PointXYZ, pcl::FCGFSignature32> bare;
  bare.setInputSource(source);
  bare.setInputTarget(target);
  bare.align(aligned);
  CHECK_FALSE(bare.hasConverged());
  CHECK(bare.getResult().message.find("FCGF") != std::string::npos);
}
