// pcl::registration::WeightedProcrustesEstimation in the pattern of PCL's test_registration_api.
#include "registration_test_utils.h"

#include <pcl_dgr/registration/weighted_procrustes_estimation.h>

#include <pcl/registration/correspondence_estimation.h>
#include <pcl/registration/icp.h>

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Estimator = pcl::registration::WeightedProcrustesEstimation<pcl::PointXYZ, pcl::PointXYZ>;
using pcl_dgr::core::ProcrustesStatus;

namespace {

struct Fixture {
  Cloud::Ptr source, target;
  Eigen::Matrix4f truth;
  Fixture()
  {
    source = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pcl_dgr_test::dataFile("stanford_bunny/pcl_test/bun4.pcd"));
    // PCL's test_registration_api reference motion.
    const Eigen::Quaternionf R = Eigen::Quaternionf(0.9f, 0.1f, -0.25f, 0.15f).normalized();
    const Eigen::Affine3f T_ref(Eigen::Translation3f(0.5f, -2.0f, 1.0f) * R);
    truth = T_ref.matrix();
    target = pcl::make_shared<Cloud>();
    pcl::transformPointCloud(*source, *target, truth);
  }
};

} // namespace

TEST_CASE("WeightedProcrustesEstimation recovers PCL's reference motion with every overload", "[estimation]")
{
  const Fixture f;
  Estimator est;
  Eigen::Matrix4f T;
  est.estimateRigidTransformation(*f.source, *f.target, T);
  CHECK(T.isApprox(f.truth, 1e-4f));
  CHECK(est.lastEstimationSucceeded());

  pcl::Indices idx(f.source->size());
  for (std::size_t i = 0; i < idx.size(); ++i)
    idx[i] = static_cast<int>(i);
  est.estimateRigidTransformation(*f.source, idx, *f.target, T);
  CHECK(T.isApprox(f.truth, 1e-4f));
  est.estimateRigidTransformation(*f.source, idx, *f.target, idx, T);
  CHECK(T.isApprox(f.truth, 1e-4f));

  pcl::Correspondences corr;
  for (std::size_t i = 0; i < f.source->size(); ++i)
    corr.emplace_back(static_cast<int>(i), static_cast<int>(i), 0.0f);
  est.estimateRigidTransformation(*f.source, *f.target, corr, T);
  CHECK(T.isApprox(f.truth, 1e-4f));
}

TEST_CASE("WeightedProcrustesEstimation uses weights only when asked", "[estimation]")
{
  Fixture f;
  // Corrupt a third of the targets; weight them out.
  std::vector<double> w(f.source->size(), 1.0);
  for (std::size_t i = 0; i < f.source->size(); i += 3) {
    (*f.target)[i].x += 0.5f;
    w[i] = 0.0;
  }
  Estimator est;
  Eigen::Matrix4f T;
  est.estimateRigidTransformation(*f.source, *f.target, T);
  CHECK_FALSE(T.isApprox(f.truth, 1e-2f)); // unweighted: pulled off
  est.setWeights(w);
  est.estimateRigidTransformation(*f.source, *f.target, T);
  CHECK(T.isApprox(f.truth, 1e-4f));
  est.clearWeights();

  // Correspondence weights: by default ignored, because CorrespondenceEstimation stores squared
  // distances in the same storage (pcl::Correspondence::weight is a union with distance).
  pcl::Correspondences corr;
  for (std::size_t i = 0; i < f.source->size(); ++i) {
    pcl::Correspondence c(static_cast<int>(i), static_cast<int>(i), 0.0f);
    c.weight = static_cast<float>(w[i]);
    corr.push_back(c);
  }
  est.estimateRigidTransformation(*f.source, *f.target, corr, T);
  CHECK_FALSE(T.isApprox(f.truth, 1e-2f));
  est.setUseCorrespondenceWeights(true);
  est.estimateRigidTransformation(*f.source, *f.target, corr, T);
  CHECK(T.isApprox(f.truth, 1e-4f));
}

TEST_CASE("WeightedProcrustesEstimation flags degenerate input and returns the identity", "[estimation][bad-input]")
{
  Cloud line, moved;
  for (int i = 0; i < 10; ++i) {
    line.push_back(pcl::PointXYZ(0.1f * i, 0.2f * i, 0.0f));
    moved.push_back(pcl::PointXYZ(0.1f * i + 1.0f, 0.2f * i, 0.0f));
  }
  Estimator est;
  Eigen::Matrix4f T = Eigen::Matrix4f::Constant(7.0f);
  est.estimateRigidTransformation(line, moved, T);
  CHECK(T.isIdentity());
  CHECK(est.getLastStatus() == ProcrustesStatus::Degenerate);

  est.setWeights(std::vector<double>(3, 1.0)); // wrong count
  est.estimateRigidTransformation(line, moved, T);
  CHECK(T.isIdentity());
  CHECK(est.getLastStatus() == ProcrustesStatus::SizeMismatch);
  est.setWeights(std::vector<double>(10, 0.0)); // no positive weight
  est.estimateRigidTransformation(line, moved, T);
  CHECK(est.getLastStatus() == ProcrustesStatus::TooFewPoints);
  est.clearWeights();

  Cloud nan = moved;
  nan[4].y = std::numeric_limits<float>::quiet_NaN();
  est.estimateRigidTransformation(line, nan, T);
  CHECK(T.isIdentity());
  CHECK(est.getLastStatus() == ProcrustesStatus::NonFinite);

  pcl::Correspondences bad{pcl::Correspondence(0, 99, 0.0f)};
  est.estimateRigidTransformation(line, moved, bad, T);
  CHECK(est.getLastStatus() == ProcrustesStatus::SizeMismatch);
}

TEST_CASE("WeightedProcrustesEstimation plugs into PCL's ICP", "[estimation]")
{
  const Fixture f;
  // A small offset that ICP can close: source moved by a few millimetres and a degree.
  Eigen::Matrix4f small = Eigen::Matrix4f::Identity();
  small.topLeftCorner<3, 3>() = Eigen::AngleAxisf(0.02f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  small(0, 3) = 0.003f;
  auto target = pcl::make_shared<Cloud>();
  pcl::transformPointCloud(*f.source, *target, small);
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setTransformationEstimation(pcl::make_shared<Estimator>());
  icp.setInputSource(f.source);
  icp.setInputTarget(target);
  icp.setMaximumIterations(50);
  icp.setMaxCorrespondenceDistance(0.05);
  Cloud out;
  icp.align(out);
  REQUIRE(icp.hasConverged());
  CHECK(icp.getFinalTransformation().isApprox(small, 1e-3f));
}
