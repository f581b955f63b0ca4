// pcl::DGRRegistration as a PCL user meets it: the Registration interface, bad input, determinism.
#include "registration_test_utils.h"

#include <pcl_dgr/registration/default_weighting.h>
#include <pcl_dgr/registration/dgr_registration.h>
#include <pcl_dgr/registration/weighted_procrustes_estimation.h>

#include <limits>
#include <thread>

#ifdef _OPENMP
#include <omp.h>
#endif

using pcl_dgr::core::RegistrationPath;
using namespace pcl_dgr_test;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

Cloud::Ptr bunnyScan(const std::string& name)
{
  return pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(dataFile("stanford_bunny/xyz/" + name));
}

void expectCleanFailure(pcl::DGRRegistration<pcl::PointXYZ>& dgr, const Cloud& source, const std::string& what)
{
  Cloud out;
  REQUIRE_NOTHROW(dgr.align(out));
  INFO("message: " << dgr.getResult().message);
  CHECK_FALSE(dgr.hasConverged());
  CHECK(dgr.getPath() == RegistrationPath::None);
  CHECK(dgr.getFinalTransformation().isIdentity());
  CHECK(dgr.getResult().message.find(what) != std::string::npos);
  CHECK(out.size() == source.size());
}

} // namespace

TEST_CASE("DGRRegistration works through a pcl::Registration reference", "[api]")
{
  const Cloud::Ptr tgt = bunnyScan("bun000.ply");
  const Cloud::Ptr src = bunnyScan("bun045.ply");
  auto dgr = pcl::make_shared<pcl::DGRRegistration<pcl::PointXYZ>>(pcl_dgr::DGRParameters::forVoxelSize(0.004));
  dgr->setWeighting(nullptr); // safeguard only: this test is about the Registration interface
  pcl::Registration<pcl::PointXYZ, pcl::PointXYZ>& reg = *dgr;
  CHECK(reg.getClassName() == "DGRRegistration");
  reg.setInputSource(src);
  reg.setInputTarget(tgt);
  Cloud out;
  reg.align(out);
  REQUIRE(reg.hasConverged());
  CHECK(out.size() == src->size());
  const auto pairs = pairList("stanford_bunny/pairs.txt");
  const Eigen::Matrix4d truth = pairs.front().ground_truth; // bun045 -> bun000
  const Eigen::Matrix4d T = reg.getFinalTransformation().cast<double>();
  CHECK(rotationErrorDeg(T, truth) < 5.0);
  CHECK(translationError(T, truth) < 0.005);
  // The output cloud is the source under the final transformation.
  const Eigen::Vector3f expected = (T.cast<float>() * src->points[100].getVector4fMap()).head<3>();
  CHECK((out[100].getVector3fMap() - expected).norm() < 1e-5);
  // PCL's fitness score works after align() (mean squared distance, compared squared).
  CHECK(reg.getFitnessScore(1e-4) < 1e-5);
  // The result struct tells the path and the stages.
  const pcl_dgr::DGRResult& r = dgr->getResult();
  CHECK(r.path == RegistrationPath::Safeguard);
  CHECK(r.safeguard_method == "correspondence_ransac");
  CHECK(r.timings.get("features_source") > 0.0);
  CHECK(r.timings.get("total") >= r.timings.get("safeguard"));
  CHECK(r.correspondences.size() == r.num_source_points);
  CHECK_FALSE(dgr->getInliers().empty());
}

TEST_CASE("DGRRegistration honours an initial guess", "[api]")
{
  const Cloud::Ptr tgt = bunnyScan("bun000.ply");
  const Cloud::Ptr src = bunnyScan("bun045.ply");
  const Eigen::Matrix4d truth = pairList("stanford_bunny/pairs.txt").front().ground_truth;
  pcl::DGRRegistration<pcl::PointXYZ> dgr(pcl_dgr::DGRParameters::forVoxelSize(0.004));
  dgr.setInputSource(src);
  dgr.setInputTarget(tgt);
  Cloud out;
  const Eigen::Matrix4d guess = randomMotion(5, 0.1);
  dgr.align(out, guess.cast<float>());
  REQUIRE(dgr.hasConverged());
  const Eigen::Matrix4d T = dgr.getFinalTransformation().cast<double>();
  CHECK(rotationErrorDeg(T, truth) < 5.0);
  CHECK(translationError(T, truth) < 0.005);
}

TEST_CASE("DGRRegistration reports bad input clearly and never crashes", "[api][bad-input]")
{
  const Cloud::Ptr good = bunnyScan("bun000.ply");
  pcl::DGRRegistration<pcl::PointXYZ> dgr(pcl_dgr::DGRParameters::forVoxelSize(0.004));

  SECTION("empty source")
  {
    auto empty = pcl::make_shared<Cloud>();
    dgr.setInputSource(good);
    dgr.setInputSource(empty); // must replace the previous cloud, not keep it
    dgr.setInputTarget(good);
    Cloud out;
    REQUIRE_NOTHROW(dgr.align(out));
    CHECK_FALSE(dgr.hasConverged());
    CHECK(dgr.getResult().message.find("source cloud is empty") != std::string::npos);
  }
  SECTION("empty target")
  {
    dgr.setInputSource(good);
    dgr.setInputTarget(pcl::make_shared<Cloud>());
    expectCleanFailure(dgr, *good, "target cloud is empty");
  }
  SECTION("all-NaN source")
  {
    auto nan = pcl::make_shared<Cloud>(*good);
    for (auto& p : nan->points)
      p.x = p.y = p.z = std::numeric_limits<float>::quiet_NaN();
    nan->is_dense = false;
    dgr.setInputSource(nan);
    dgr.setInputTarget(good);
    expectCleanFailure(dgr, *nan, "too few finite points");
  }
  SECTION("a single point")
  {
    auto one = pcl::make_shared<Cloud>();
    one->push_back(pcl::PointXYZ(0.1f, 0.2f, 0.3f));
    dgr.setInputSource(one);
    dgr.setInputTarget(good);
    expectCleanFailure(dgr, *one, "too few finite points");
  }
  SECTION("mismatched feature counts")
  {
    const PreparedCloud& p = prepared(dataFile("stanford_bunny/xyz/bun000.ply"), 0.004);
    dgr.setInputSource(p.voxels);
    dgr.setInputTarget(p.voxels);
    auto fewer = pcl::make_shared<pcl::PointCloud<pcl::FPFHSignature33>>(*p.features);
    fewer->resize(fewer->size() - 1);
    dgr.setSourceFeatures(fewer);
    dgr.setTargetFeatures(p.features);
    expectCleanFailure(dgr, *p.voxels, "mismatched feature count");
  }
  SECTION("features for one cloud only")
  {
    const PreparedCloud& p = prepared(dataFile("stanford_bunny/xyz/bun000.ply"), 0.004);
    dgr.setInputSource(p.voxels);
    dgr.setInputTarget(p.voxels);
    dgr.setSourceFeatures(p.features);
    expectCleanFailure(dgr, *p.voxels, "only one of the two clouds");
  }
  SECTION("invalid voxel size")
  {
    dgr.setInputSource(good);
    dgr.setInputTarget(good);
    dgr.setVoxelSize(-1.0);
    expectCleanFailure(dgr, *good, "voxel_size");
  }
  SECTION("coordinates beyond the voxel grid")
  {
    auto far = pcl::make_shared<Cloud>(*good);
    for (auto& p : far->points)
      p.x += 1e8f;
    dgr.setInputSource(far);
    dgr.setInputTarget(good);
    expectCleanFailure(dgr, *far, "exceed the voxel grid");
  }
  SECTION("a voxel size too small for the grid")
  {
    dgr.setInputSource(good);
    dgr.setInputTarget(good);
    dgr.setVoxelSize(1e-12);
    expectCleanFailure(dgr, *good, "exceed the voxel grid");
  }
  SECTION("a voxel size larger than the clouds")
  {
    dgr.setInputSource(good);
    dgr.setInputTarget(good);
    dgr.setVoxelSize(10.0);
    expectCleanFailure(dgr, *good, "too large for the clouds");
  }
  SECTION("degenerate geometry: all points on a line")
  {
    auto line = pcl::make_shared<Cloud>();
    for (int i = 0; i < 500; ++i)
      line->push_back(pcl::PointXYZ(0.002f * i, 0.0f, 0.0f));
    dgr.setInputSource(line);
    dgr.setInputTarget(line);
    Cloud out;
    REQUIRE_NOTHROW(dgr.align(out));
    // A line has no rotation about itself: whatever happens, no pose may be claimed.
    CHECK_FALSE(dgr.hasConverged());
    CHECK(dgr.getFinalTransformation().allFinite());
  }
}

TEST_CASE("DGRRegistration is deterministic for a seed and across thread counts", "[api][determinism]")
{
  const PreparedCloud& src = prepared(dataFile("stanford_bunny/xyz/bun090.ply"), 0.004);
  const PreparedCloud& tgt = prepared(dataFile("stanford_bunny/xyz/bun000.ply"), 0.004);
  auto run = [&](int threads, std::uint64_t seed) {
    pcl_dgr::DGRParameters p = pcl_dgr::DGRParameters::forVoxelSize(0.004);
    p.threads = threads;
    p.seed = seed;
    pcl::DGRRegistration<pcl::PointXYZ> dgr(p);
    dgr.setInputSource(src.voxels);
    dgr.setSourceFeatures(src.features);
    dgr.setInputTarget(tgt.voxels);
    dgr.setTargetFeatures(tgt.features);
    Cloud out;
    dgr.align(out);
    REQUIRE(dgr.hasConverged());
    return dgr.getFinalTransformation();
  };
  const Eigen::Matrix4f a = run(1, 3), b = run(1, 3), c = run(2, 3);
  CHECK(a == b);
  CHECK((a - c).cwiseAbs().maxCoeff() < 1e-5f); // float noise at most
}

TEST_CASE("Registrations sharing one network and one Procrustes estimator run in parallel threads", "[api][threads]")
{
  // PCL lets several threads use one const estimator; DGRRegistration objects share the default
  // network. Concurrent runs must give exactly what the same runs give one after the other.
  const auto pairs = pairList("3dmatch/pairs.txt");
  const PreparedCloud& a_src = prepared(pairs[0].source_path, 0.05);
  const PreparedCloud& a_tgt = prepared(pairs[0].target_path, 0.05);
  const PreparedCloud& b_src = prepared(pairs[2].source_path, 0.05);
  const PreparedCloud& b_tgt = prepared(pairs[2].target_path, 0.05);
  const auto weighting = pcl_dgr::defaultWeighting();
  auto run = [&](const PreparedCloud& s, const PreparedCloud& t) {
    pcl_dgr::DGRParameters p = pcl_dgr::DGRParameters::indoor();
    p.front_end.downsample = false;
    p.threads = 1;
    pcl::DGRRegistration<pcl::PointXYZ> dgr(p);
    dgr.setWeighting(weighting);
    dgr.setInputSource(s.voxels);
    dgr.setInputTarget(t.voxels);
    Cloud out;
    dgr.align(out);
    return dgr.getResult().transformation;
  };
  pcl::registration::WeightedProcrustesEstimation<pcl::PointXYZ, pcl::PointXYZ> shared_estimator;
  auto estimate = [&](const PreparedCloud& s) {
    pcl::Correspondences c;
    for (int i = 0; i < 200; ++i)
      c.emplace_back(i, i, 0.0f);
    Eigen::Matrix4f T;
    for (int repeat = 0; repeat < 50; ++repeat)
      shared_estimator.estimateRigidTransformation(*s.voxels, *s.voxels, c, T);
    return T;
  };
  const Eigen::Matrix4d seq_a = run(a_src, a_tgt), seq_b = run(b_src, b_tgt);
  Eigen::Matrix4d par_a, par_b;
  Eigen::Matrix4f est_a, est_b;
  std::thread ta([&] {
    par_a = run(a_src, a_tgt);
    est_a = estimate(a_src);
  });
  std::thread tb([&] {
    par_b = run(b_src, b_tgt);
    est_b = estimate(b_src);
  });
  ta.join();
  tb.join();
  CHECK(par_a == seq_a);
  CHECK(par_b == seq_b);
  CHECK(est_a.isApprox(Eigen::Matrix4f::Identity(), 1e-4f));
  CHECK(est_b.isApprox(Eigen::Matrix4f::Identity(), 1e-4f));
  CHECK(shared_estimator.lastEstimationSucceeded());
}
