// The SampleConsensusPrerejective interface of pcl::DGRRegistration: each setter has the effect its
// documentation states, on PCL's tutorial pair (chef in the rs1 scene), with the features DGR
// computes itself at the voxel it reads off the clouds.
#include "test_support.h"

#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/registration/dgr_registration.h>

#include <pcl/common/transforms.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>

#include <catch2/catch.hpp>

#include <algorithm>
#include <fstream>
#include <set>

namespace {

using Point = pcl::PointNormal;
using Cloud = pcl::PointCloud<Point>;
using Dgr = pcl::DGRRegistration<Point, Point, pcl::FPFHSignature33>;

struct TutorialPair {
  Cloud::Ptr object{new Cloud}, scene{new Cloud};
  Eigen::Matrix4d reference = Eigen::Matrix4d::Identity();
};

// The tutorial's clouds on its 5 mm grid; the reference pose from pairs.txt.
const TutorialPair& tutorialPair()
{
  static const TutorialPair pair = [] {
    TutorialPair p;
    pcl_dgr::io::loadPointCloud(pcl_dgr_test::dataFile("pcl_tutorial/chef.pcd"), *p.object);
    pcl_dgr::io::loadPointCloud(pcl_dgr_test::dataFile("pcl_tutorial/rs1.pcd"), *p.scene);
    pcl::VoxelGrid<Point> grid;
    grid.setLeafSize(0.005f, 0.005f, 0.005f);
    for (Cloud::Ptr* c : {&p.object, &p.scene}) {
      Cloud::Ptr out(new Cloud);
      grid.setInputCloud(*c);
      grid.filter(*out);
      *c = out;
    }
    std::ifstream in(pcl_dgr_test::dataFile("pcl_tutorial/pairs.txt"));
    std::string src, tgt;
    in >> src >> tgt;
    for (int k = 0; k < 16; ++k)
      in >> p.reference(k / 4, k % 4);
    REQUIRE(in);
    return p;
  }();
  return pair;
}

// Source indices whose nearest scene point lies within `threshold` under `pose`, by PCL's k-d tree.
pcl::Indices bruteForceInliers(const Cloud& source, const pcl::Indices& indices, const Cloud::ConstPtr& target,
                               const Eigen::Matrix4f& pose, double threshold)
{
  pcl::KdTreeFLANN<Point> tree;
  tree.setInputCloud(target);
  pcl::Indices out, nn(1);
  std::vector<float> d(1);
  for (const auto i : indices) {
    Point p = source[static_cast<std::size_t>(i)];
    p.getVector3fMap() = pose.topLeftCorner<3, 3>() * p.getVector3fMap() + pose.topRightCorner<3, 1>();
    if (tree.nearestKSearch(p, 1, nn, d) == 1 && d[0] < threshold * threshold)
      out.push_back(i);
  }
  return out;
}

pcl::Indices allIndices(const Cloud& c)
{
  pcl::Indices all(c.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    all[i] = static_cast<pcl::index_t>(i);
  return all;
}

} // namespace

TEST_CASE("the voxel is read off the clouds and the tutorial's object is registered", "[registration][tutorial]")
{
  const TutorialPair& p = tutorialPair();
  Dgr dgr;
  dgr.setInputSource(p.object);
  dgr.setInputTarget(p.scene);
  Cloud aligned;
  dgr.align(aligned);
  INFO(dgr.getResult().message);
  CHECK(dgr.getResult().voxel_size > 0.004);
  CHECK(dgr.getResult().voxel_size < 0.008);
  const Eigen::Matrix4d T = dgr.getFinalTransformation().cast<double>();
  CHECK(pcl_dgr_test::rotationErrorDeg(T, p.reference) < 5.0);
  // Without the caller's inlier fraction the calibrated confidence decides; output is the source
  // under the pose exactly when the pose converged.
  REQUIRE(aligned.size() == p.object->size());
  const Eigen::Vector3f moved = dgr.getFinalTransformation().topLeftCorner<3, 3>() * (*p.object)[7].getVector3fMap() +
                                dgr.getFinalTransformation().topRightCorner<3, 1>();
  const Eigen::Vector3f expected = dgr.hasConverged() ? moved : (*p.object)[7].getVector3fMap();
  CHECK((aligned[7].getVector3fMap() - expected).norm() < 1e-5f);
}

TEST_CASE("getInliers() are the source points within the inlier threshold, as PCL counts them",
          "[registration][tutorial]")
{
  const TutorialPair& p = tutorialPair();
  Dgr dgr;
  dgr.setInputSource(p.object);
  dgr.setInputTarget(p.scene);
  dgr.setMaxCorrespondenceDistance(0.0125);
  Cloud aligned;
  dgr.align(aligned);
  CHECK(pcl_dgr_test::rotationErrorDeg(dgr.getFinalTransformation().cast<double>(), p.reference) < 5.0);
  const pcl::Indices expected =
      bruteForceInliers(*p.object, allIndices(*p.object), p.scene, dgr.getFinalTransformation(), 0.0125);
  // A point at the threshold may fall either way in float vs double.
  CHECK(std::abs(static_cast<long>(dgr.getInliers().size()) - static_cast<long>(expected.size())) <= 2);
  CHECK(dgr.getInliers().size() > p.object->size() / 4);
  CHECK(dgr.getParameters().inlier_threshold == Approx(0.0125));
}

TEST_CASE("setInlierFraction() decides hasConverged(), and output is transformed only on convergence",
          "[registration][tutorial]")
{
  const TutorialPair& p = tutorialPair();
  Dgr dgr;
  dgr.setInputSource(p.object);
  dgr.setInputTarget(p.scene);
  dgr.setMaxCorrespondenceDistance(0.0125);
  dgr.setInlierFraction(0.25f);
  Cloud aligned;
  dgr.align(aligned);
  CHECK(dgr.hasConverged());
  const std::size_t inliers = dgr.getInliers().size();
  CHECK(inliers >= p.object->size() / 4);

  dgr.setInlierFraction(0.95f); // no pose of a partly seen object has 95 % of it on the scene
  dgr.align(aligned);
  CHECK_FALSE(dgr.hasConverged());
  CHECK(dgr.getResult().message.find("inlier fraction") != std::string::npos);
  CHECK(dgr.getInliers().size() == inliers); // the same pose, now not accepted
  REQUIRE(aligned.size() == p.object->size());
  CHECK((aligned[3].getVector3fMap() - (*p.object)[3].getVector3fMap()).norm() == 0.0f);
}

TEST_CASE("setMaximumIterations() caps the safeguard, and getFinalNumIteration() reports what it ran",
          "[registration][tutorial]")
{
  const TutorialPair& p = tutorialPair();
  Dgr dgr;
  dgr.setInputSource(p.object);
  dgr.setInputTarget(p.scene);
  Cloud aligned;
  for (const int cap : {1500, 50000}) {
    dgr.setMaximumIterations(cap);
    dgr.align(aligned);
    CAPTURE(cap);
    CHECK(dgr.getParameters().safeguard.ransac.max_hypotheses == cap);
    CHECK(dgr.getFinalNumIteration() > 0);
    CHECK(dgr.getFinalNumIteration() <= cap);
  }
  // Set through the base class, as code written for any pcl::Registration does.
  pcl::Registration<Point, Point>& base = dgr;
  base.setMaximumIterations(1200);
  base.align(aligned);
  CHECK(dgr.getFinalNumIteration() <= 1200);
}

TEST_CASE("samples, correspondence randomness and similarity reach the safeguard and bad values are refused",
          "[registration][tutorial]")
{
  const TutorialPair& p = tutorialPair();
  Dgr dgr;
  dgr.setInputSource(p.object);
  dgr.setInputTarget(p.scene);
  dgr.setMaxCorrespondenceDistance(0.0125); // the tutorial's acceptance rule
  dgr.setInlierFraction(0.25f);
  dgr.setNumberOfSamples(4);
  dgr.setCorrespondenceRandomness(5);
  dgr.setSimilarityThreshold(0.9f);
  CHECK(dgr.getNumberOfSamples() == 4);
  CHECK(dgr.getCorrespondenceRandomness() == 5);
  CHECK(dgr.getSimilarityThreshold() == Approx(0.9f));
  Cloud aligned;
  dgr.align(aligned);
  CHECK(dgr.hasConverged());
  bool pooled = false; // the k-nearest pool is matched only when k > 1
  for (const auto& s : dgr.getResult().timings.stages)
    pooled = pooled || s.first == "matching_k_nearest";
  CHECK(pooled);

  const auto refused = [&](const std::string& what) {
    dgr.align(aligned);
    CHECK_FALSE(dgr.hasConverged());
    CHECK(dgr.getResult().message.find(what) != std::string::npos);
  };
  dgr.setNumberOfSamples(2);
  refused("sample size");
  dgr.setNumberOfSamples(3);
  dgr.setCorrespondenceRandomness(0);
  refused("correspondence_randomness");
  dgr.setCorrespondenceRandomness(1);
  dgr.setSimilarityThreshold(1.0f);
  refused("similarity");
  dgr.setSimilarityThreshold(0.0f);
  dgr.setInlierFraction(1.5f);
  refused("inlier_fraction");
}

TEST_CASE("setIndices() registers only those source points and reports indices into the input",
          "[registration][tutorial]")
{
  const TutorialPair& p = tutorialPair();
  auto half = pcl::make_shared<pcl::Indices>();
  for (std::size_t i = 0; i < p.object->size(); ++i)
    if (i % 10 != 3) // every point but one in ten: the object keeps its sampling density
      half->push_back(static_cast<pcl::index_t>(i));
  Dgr dgr;
  dgr.setInputSource(p.object);
  dgr.setIndices(half);
  dgr.setInputTarget(p.scene);
  dgr.setMaxCorrespondenceDistance(0.0125); // the tutorial's acceptance rule
  dgr.setInlierFraction(0.25f);
  Cloud aligned;
  dgr.align(aligned);
  INFO(dgr.getResult().message);
  CHECK(aligned.size() == half->size()); // as pcl::Registration::align() sizes it
  const std::set<pcl::index_t> allowed(half->begin(), half->end());
  for (const auto i : dgr.getInliers())
    CHECK(allowed.count(i) == 1);
  for (const auto& c : dgr.getResult().correspondences)
    CHECK(allowed.count(c.index_query) == 1);
  CHECK(dgr.hasConverged());
  CHECK(pcl_dgr_test::rotationErrorDeg(dgr.getFinalTransformation().cast<double>(), p.reference) < 10.0);

  auto bad = pcl::make_shared<pcl::Indices>(pcl::Indices{0, static_cast<pcl::index_t>(p.object->size() + 5)});
  dgr.setIndices(bad); // pcl::Registration::align() would read the indexed point before any check
  dgr.align(aligned);
  CHECK_FALSE(dgr.hasConverged());
  CHECK(dgr.getResult().message.find("outside the source cloud") != std::string::npos);
  dgr.setIndices(pcl::IndicesPtr()); // back to every point
  dgr.align(aligned);
  CHECK(aligned.size() == p.object->size());
}

TEST_CASE("a guess competes with the estimated pose, as in SampleConsensusPrerejective", "[registration][tutorial]")
{
  const TutorialPair& p = tutorialPair();
  Dgr dgr;
  dgr.setInputSource(p.object);
  dgr.setInputTarget(p.scene);
  dgr.setMaxCorrespondenceDistance(0.0125);
  dgr.setInlierFraction(0.25f);
  dgr.setMaximumIterations(1); // one hypothesis: no usable estimate of its own
  dgr.setUseICP(false);
  Cloud aligned;
  dgr.align(aligned, p.reference.cast<float>());
  INFO(dgr.getResult().message);
  CHECK(dgr.getPath() == pcl_dgr::core::RegistrationPath::Guess);
  CHECK(dgr.hasConverged());
  CHECK(dgr.getFinalTransformation().isApprox(p.reference.cast<float>(), 1e-5f));

  // A wrong guess loses to the estimate.
  dgr.setMaximumIterations(50000);
  dgr.setUseICP(true);
  Eigen::Matrix4f wrong = p.reference.cast<float>();
  wrong.block<3, 1>(0, 3) += Eigen::Vector3f(0.3f, 0.0f, 0.0f);
  dgr.align(aligned, wrong);
  CHECK(dgr.getPath() != pcl_dgr::core::RegistrationPath::Guess);
  CHECK(dgr.hasConverged());
}

TEST_CASE("a pose on a few dozen voxels is not reported converged", "[registration][tutorial]")
{
  // The indoor preset's 5 cm voxels leave the 30 cm object a few dozen voxels: whatever pose comes
  // out is not evidence.
  const TutorialPair& p = tutorialPair();
  Dgr dgr(pcl_dgr::DGRParameters::indoor());
  dgr.setInputSource(p.object);
  dgr.setInputTarget(p.scene);
  Cloud aligned;
  dgr.align(aligned);
  INFO(dgr.getResult().message);
  CHECK(dgr.getResult().num_source_points < 100);
  CHECK_FALSE(dgr.hasConverged());
  CHECK(dgr.getResult().message.find("voxels") != std::string::npos);
  CHECK(dgr.getResult().message.find("not trusted") != std::string::npos);
}

TEST_CASE("the k-nearest safeguard gives the same pose with 1 and 2 threads and is seeded", "[registration][tutorial]")
{
  const TutorialPair& p = tutorialPair();
  const auto run = [&](int threads, std::uint64_t seed) {
    Dgr dgr;
    dgr.setInputSource(p.object);
    dgr.setInputTarget(p.scene);
    dgr.setCorrespondenceRandomness(5);
    dgr.setSimilarityThreshold(0.9f);
    dgr.setMaxCorrespondenceDistance(0.0125);
    dgr.setInlierFraction(0.25f);
    dgr.setNumberOfThreads(threads);
    dgr.setSeed(seed);
    Cloud aligned;
    dgr.align(aligned);
    return std::make_pair(dgr.getFinalTransformation(), dgr.getInliers().size());
  };
  const auto one = run(1, 0), two = run(2, 0);
  CHECK(one.first.isApprox(two.first, 1e-5f));
  CHECK(one.second == two.second);
  const auto again = run(2, 0);
  CHECK(again.first == two.first);
}

TEST_CASE("the network weighs the object's correspondences at the voxel read off the clouds, and not where the "
          "clouds span too few voxels",
          "[registration][tutorial]")
{
  // The network sees integer voxel coordinates: at the automatic voxel the object spans a few
  // dozen voxels, as rooms do at 5 cm, so it is used; at the indoor preset's 5 cm it spans a
  // handful and the safeguard decides unguided, saying why.
  const TutorialPair& p = tutorialPair();
  Dgr automatic;
  automatic.setInputSource(p.object);
  automatic.setInputTarget(p.scene);
  Cloud aligned;
  automatic.align(aligned);
  const pcl_dgr::DGRResult& a = automatic.getResult();
  INFO(a.message);
  CHECK(a.automatic_voxel_size == a.voxel_size);
  CHECK(a.voxels_across >= pcl_dgr::DGRParameters{}.weighting.network_min_voxels_across);
  CHECK(a.voxels_across <= pcl_dgr::DGRParameters{}.weighting.network_max_voxels_across);
  CHECK(a.weighting == "convnet6d");
  CHECK(a.weights.size() == a.correspondences.size());

  Dgr coarse(pcl_dgr::DGRParameters::indoor());
  coarse.setInputSource(p.object);
  coarse.setInputTarget(p.scene);
  coarse.align(aligned);
  const pcl_dgr::DGRResult& c = coarse.getResult();
  INFO(c.message);
  CHECK(c.voxels_across < pcl_dgr::DGRParameters{}.weighting.network_min_voxels_across);
  CHECK(c.weighting == "convnet6d (not used)");
  CHECK(c.weights.empty());
  CHECK(c.message.find("voxels across") != std::string::npos);
  // The automatic voxel is reported even when the caller chose another.
  CHECK(c.automatic_voxel_size == Approx(a.automatic_voxel_size));
}
