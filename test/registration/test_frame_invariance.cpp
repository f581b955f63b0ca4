// The default pipeline (FPFH, the shipped network, the guided safeguard, the confidence) on clouds
// given in any frame, and on pairs that cannot be registered.
#include "registration_test_utils.h"

#include <pcl_dgr/core/rigid_transform.h>
#include <pcl_dgr/registration/dgr_registration.h>
#include <pcl_dgr/synth/synth.h>

#include <pcl/common/common.h>
#include <pcl/common/transforms.h>

#include <random>

using pcl_dgr::core::RegistrationPath;
using namespace pcl_dgr_test;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

struct Run {
  bool converged = false;
  RegistrationPath path = RegistrationPath::None;
  double confidence = 0.0;
  double re = 0.0, te = 0.0; ///< of the pose from the source's file frame
  std::string message;
};

// Moves the source's raw points by M, as a user's cloud arrives, and registers with the defaults.
Run registerMoved(const pcl_dgr::io::RegistrationPair& pair, const Eigen::Matrix4d& M)
{
  auto source = pcl::make_shared<Cloud>();
  pcl::transformPointCloud(*rawCloud(pair.source_path), *source, M.cast<float>());
  pcl::DGRRegistration<pcl::PointXYZ> dgr;
  dgr.setInputSource(source);
  dgr.setInputTarget(rawCloud(pair.target_path));
  Cloud aligned;
  dgr.align(aligned);
  const Eigen::Matrix4d estimate = dgr.getFinalTransformation().cast<double>() * M;
  Run r;
  r.converged = dgr.hasConverged();
  r.path = dgr.getPath();
  r.confidence = dgr.getResult().confidence;
  r.re = rotationErrorDeg(estimate, pair.ground_truth);
  r.te = translationError(estimate, pair.ground_truth);
  r.message = dgr.getResult().message;
  return r;
}

} // namespace

TEST_CASE("Every moved copy of the redkitchen pairs registers correctly and converges", "[integration][3dmatch][frame]")
{
  // Rotations over the whole sphere and translations up to 5 m per axis, applied to the file's
  // points before voxels and features.
  const auto pairs = pairList("3dmatch/pairs.txt");
  REQUIRE(pairs.size() >= 9);
  int dgr_path = 0, total = 0;
  for (std::size_t p = 0; p < pairs.size(); ++p)
    for (int k = -1; k < 3; ++k) {
      const Eigen::Matrix4d M = k < 0 ? Eigen::Matrix4d::Identity() : randomMotion(1000 + 10 * p + k, 5.0);
      const Run r = registerMoved(pairs[p], M);
      INFO(pairs[p].name << " motion " << k << ": RE " << r.re << " deg, TE " << r.te << " m, path "
                         << pcl_dgr::core::toString(r.path) << ", confidence " << r.confidence << ": " << r.message);
      CHECK(r.re < 15.0);
      CHECK(r.te < 0.3);
      CHECK(r.converged);
      dgr_path += r.path == RegistrationPath::Dgr ? 1 : 0;
      ++total;
    }
  INFO(dgr_path << " of " << total << " problems took the DGR path");
  CHECK(dgr_path >= total / 2);
}

TEST_CASE("Pairs that cannot be registered are not reported as converged", "[integration][confidence]")
{
  const auto pairs = pairList("3dmatch/pairs.txt");
  const Cloud::Ptr kitchen = rawCloud(pairs.front().target_path);

  SECTION("a real fragment against a random scatter of points in its bounding box")
  {
    Eigen::Vector4f lo, hi;
    pcl::getMinMax3D(*kitchen, lo, hi);
    std::mt19937 gen(3);
    auto scatter = pcl::make_shared<Cloud>();
    for (int i = 0; i < 20000; ++i) {
      std::uniform_real_distribution<float> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), uz(lo.z(), hi.z());
      scatter->push_back(pcl::PointXYZ(ux(gen), uy(gen), uz(gen)));
    }
    pcl::DGRRegistration<pcl::PointXYZ> dgr;
    dgr.setInputSource(scatter);
    dgr.setInputTarget(kitchen);
    Cloud out;
    dgr.align(out);
    INFO(dgr.getResult().message);
    CHECK_FALSE(dgr.hasConverged());
    CHECK(dgr.getResult().message.find("confidence") != std::string::npos);
  }

  SECTION("a plane against a plane: every slide along it fits")
  {
    std::mt19937 gen(5);
    std::normal_distribution<float> noise(0.0f, 0.003f);
    auto plane = [&](float size) {
      auto c = pcl::make_shared<Cloud>();
      for (float x = 0; x < size; x += 0.01f)
        for (float y = 0; y < size; y += 0.01f)
          c->push_back(pcl::PointXYZ(x, y, noise(gen)));
      return c;
    };
    const Cloud::Ptr a = plane(2.0f), b = plane(2.5f);
    pcl::DGRRegistration<pcl::PointXYZ> dgr;
    dgr.setInputSource(a);
    dgr.setInputTarget(b);
    Cloud out;
    dgr.align(out);
    INFO(dgr.getResult().message << "; constraint " << dgr.getResult().confidence_features.constraint);
    CHECK_FALSE(dgr.hasConverged());
    CHECK(dgr.getResult().confidence_features.constraint < 0.01);
  }

  SECTION("fragments of two unrelated synthetic rooms")
  {
    pcl_dgr::synth::DatasetParams p;
    p.num_scenes = 2;
    p.fragments_per_scene = 2;
    p.frames_per_fragment = 8;
    p.num_pairs = 2;
    p.min_overlap = 0.3;
    p.max_overlap = 0.9;
    p.bin_width = 0.6;
    p.camera = pcl_dgr::synth::CameraIntrinsics::kinect(160, 120);
    p.fusion.voxel_size = 0.012;
    const pcl_dgr::synth::Dataset data = pcl_dgr::synth::generateDataset(p, 31337);
    auto cloudOf = [&](std::size_t f) {
      auto c = pcl::make_shared<Cloud>();
      for (const Eigen::Vector3f& q : data.fragments[f].points)
        c->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
      return c;
    };
    int unrelated = 0;
    for (std::size_t a = 0; a < data.fragments.size(); ++a)
      for (std::size_t b = 0; b < data.fragments.size(); ++b) {
        if (data.fragments[a].scene == data.fragments[b].scene)
          continue;
        pcl::DGRRegistration<pcl::PointXYZ> dgr;
        dgr.setInputSource(cloudOf(a));
        dgr.setInputTarget(cloudOf(b));
        Cloud out;
        dgr.align(out);
        INFO("fragment " << a << " (room " << data.fragments[a].scene << ") -> " << b << " (room "
                         << data.fragments[b].scene << "): " << dgr.getResult().message);
        CHECK_FALSE(dgr.hasConverged());
        ++unrelated;
      }
    CHECK(unrelated >= 4);
  }
}
