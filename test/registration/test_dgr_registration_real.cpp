// Integration tests of pcl::DGRRegistration on real scans from PCL_DGR_DATA_DIR.
#include "registration_test_utils.h"

#include <pcl_dgr/core/rigid_transform.h>
#include <pcl_dgr/registration/dgr_registration.h>

#include <algorithm>

using pcl_dgr::core::RegistrationPath;
using namespace pcl_dgr_test;

namespace {

struct Outcome {
  bool converged;
  RegistrationPath path;
  double re, te;
};

Outcome registerPair(const pcl_dgr::io::RegistrationPair& pair, const Eigen::Matrix4d& motion,
                     const pcl_dgr::DGRParameters& params, bool oracle)
{
  const PreparedCloud& src = prepared(pair.source_path, params.voxel_size);
  const PreparedCloud& tgt = prepared(pair.target_path, params.voxel_size);
  const Eigen::Matrix4d truth = pair.ground_truth * motion.inverse();
  pcl::DGRRegistration<pcl::PointXYZ> dgr(params);
  dgr.setInputSource(moved(*src.voxels, motion));
  dgr.setSourceFeatures(src.features); // FPFH is invariant to the rigid motion of its cloud
  dgr.setInputTarget(tgt.voxels);
  dgr.setTargetFeatures(tgt.features);
  if (oracle)
    dgr.setWeighting(std::make_shared<pcl_dgr::core::GroundTruthWeighting>(truth));
  else
    dgr.setWeighting(nullptr);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  dgr.align(aligned);
  const Eigen::Matrix4d T = dgr.getFinalTransformation().cast<double>();
  return {dgr.hasConverged(), dgr.getPath(), rotationErrorDeg(T, truth), translationError(T, truth)};
}

double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

const std::uint64_t kRotationSeeds[] = {11, 22, 33};

} // namespace

TEST_CASE("safeguard path registers the redkitchen 3DMatch pairs under random rotations", "[integration][3dmatch]")
{
  const auto pairs = pairList("3dmatch/pairs.txt");
  REQUIRE(pairs.size() >= 9);
  const pcl_dgr::DGRParameters params = pcl_dgr::DGRParameters::indoor();
  int converged = 0, total = 0;
  for (const auto& pair : pairs) {
    for (int r = -1; r < 3; ++r) {
      const Eigen::Matrix4d M = r < 0 ? Eigen::Matrix4d::Identity() : randomMotion(kRotationSeeds[r]);
      const Outcome o = registerPair(pair, M, params, false);
      INFO(pair.name << " rotation " << r << ": RE " << o.re << " deg, TE " << o.te << " m");
      converged += o.converged ? 1 : 0;
      ++total;
      CHECK(o.path == RegistrationPath::Safeguard);
      CHECK(o.re < 15.0);
      CHECK(o.te < 0.3);
    }
  }
  // Without weights the out-of-domain calibration decides, at out_of_domain_min_confidence 0.96;
  // two of these 36 right poses stay at 0.94-0.95.
  INFO(converged << " of " << total << " unweighted safeguard registrations converged");
  CHECK(converged >= 0.8 * total);
}

TEST_CASE("DGR path with oracle weights reaches centimetre accuracy on the redkitchen pairs", "[integration][3dmatch]")
{
  // Weighted Procrustes + robust refinement alone (no ICP), weights from ground-truth inlier labels.
  const auto pairs = pairList("3dmatch/pairs.txt");
  pcl_dgr::DGRParameters params = pcl_dgr::DGRParameters::indoor();
  params.icp.enabled = false;
  std::vector<double> tes, res;
  for (const auto& pair : pairs)
    for (int r = -1; r < 3; ++r) {
      const Eigen::Matrix4d M = r < 0 ? Eigen::Matrix4d::Identity() : randomMotion(kRotationSeeds[r]);
      const Outcome o = registerPair(pair, M, params, true);
      INFO(pair.name << " rotation " << r << ": RE " << o.re << " deg, TE " << o.te << " m");
      CHECK(o.converged);
      CHECK(o.path == RegistrationPath::Dgr);
      // Oracle labels accept correspondences up to 4 voxels (20 cm) off, which bounds a single
      // pose's accuracy; the medians below are the claim.
      CHECK(o.re < 4.0);
      CHECK(o.te < 0.10);
      tes.push_back(o.te);
      res.push_back(o.re);
    }
  INFO("median TE " << median(tes) << " m, median RE " << median(res) << " deg");
  CHECK(median(tes) < 0.04);
  CHECK(median(res) < 1.5);
}

TEST_CASE("safeguard and oracle DGR paths register the Stanford bunny scans", "[integration][bunny]")
{
  // The bunny is 0.15 m across, so the 3DMatch thresholds (15 deg, 0.3 m) only bound the rotation;
  // a scale-aware criterion (5 deg, 15 mm) is counted as well. Registration is over the 24 scan
  // pairs, once as given and once under a random motion (PCL's 1 cm subsamples bun4/bun0 are
  // tested at their own resolution below).
  std::vector<pcl_dgr::io::RegistrationPair> pairs;
  for (const auto& p : pairList("stanford_bunny/pairs.txt"))
    if (p.source_path.find("pcl_test") == std::string::npos)
      pairs.push_back(p);
  REQUIRE(pairs.size() == 24);
  const pcl_dgr::DGRParameters params = pcl_dgr::DGRParameters::forVoxelSize(0.004);
  pcl_dgr::DGRParameters oracle_params = params;
  oracle_params.icp.enabled = false;
  oracle_params.weighting.policy.min_weight_sum = 50.0; // the scans have only ~1-2k voxels (bun4: 350)
  int ok_3dmatch = 0, ok_tight = 0, total = 0, converged = 0;
  std::vector<double> oracle_te, oracle_re;
  for (const auto& pair : pairs) {
    for (int r = -1; r < 1; ++r) {
      const Eigen::Matrix4d M = r < 0 ? Eigen::Matrix4d::Identity() : randomMotion(kRotationSeeds[r], 0.2);
      const Outcome s = registerPair(pair, M, params, false);
      INFO(pair.name << " rotation " << r << ": safeguard RE " << s.re << " deg, TE " << s.te << " m");
      // Without weights the out-of-domain calibration decides: it may withhold a right pose (its
      // 0.96 threshold keeps a third of the right bunny poses of its calibration set,
      // cross-validated), but it must not vouch for a wrong one.
      converged += s.converged ? 1 : 0;
      if (s.converged)
        CHECK((s.re < 15.0 && s.te < 0.3));
      CHECK(s.path == RegistrationPath::Safeguard);
      ok_3dmatch += (s.re < 15.0 && s.te < 0.3) ? 1 : 0;
      ok_tight += (s.re < 5.0 && s.te < 0.015) ? 1 : 0;
      ++total;
      const Outcome o = registerPair(pair, M, oracle_params, true);
      INFO(pair.name << " rotation " << r << ": oracle DGR RE " << o.re << " deg, TE " << o.te << " m");
      // Oracle labels use the reference's 4-voxel radius (16 mm here, a tenth of the bunny), which
      // bounds how exact a pose they can give: about 10 degrees at most on a low-overlap pair, 2
      // degrees typically. Under a random motion the rotation error also shows up in TE through the
      // lever arm to the origin.
      CHECK(o.path == RegistrationPath::Dgr);
      CHECK(o.re < 10.0);
      CHECK(o.te < 0.04);
      oracle_te.push_back(o.te);
      oracle_re.push_back(o.re);
    }
  }
  INFO(ok_3dmatch << " / " << ok_tight << " of " << total
                  << " safeguard registrations within 15 deg, 0.3 m / 5 deg, 15 mm");
  CHECK(ok_3dmatch >= 0.95 * total);
  CHECK(ok_tight >= 0.85 * total);
  INFO(converged << " of " << total << " safeguard registrations converged");
  CHECK(converged >= 0.3 * total);
  INFO("oracle median TE " << median(oracle_te) << " m, median RE " << median(oracle_re) << " deg");
  CHECK(median(oracle_te) < 0.006); // 4 % of the object size
  CHECK(median(oracle_re) < 2.5);
}

TEST_CASE("PCL's own test pair bun4 -> bun0 registers at its 1 cm resolution", "[integration][bunny]")
{
  pcl_dgr::io::RegistrationPair pair;
  for (const auto& p : pairList("stanford_bunny/pairs.txt"))
    if (p.source_path.find("bun4.pcd") != std::string::npos)
      pair = p;
  REQUIRE_FALSE(pair.source_path.empty());
  const pcl_dgr::DGRParameters params = pcl_dgr::DGRParameters::forVoxelSize(0.01);
  for (int r = -1; r < 3; ++r) {
    const Eigen::Matrix4d M = r < 0 ? Eigen::Matrix4d::Identity() : randomMotion(kRotationSeeds[r], 0.2);
    const Outcome s = registerPair(pair, M, params, false);
    INFO("rotation " << r << ": RE " << s.re << " deg, TE " << s.te << " m");
    // 11 voxels across and no weights: the out-of-domain confidence of these right poses is
    // 0.90-0.94, below its 0.96, so the pose is returned but not vouched for.
    CHECK(s.re < 5.0);
    CHECK(s.te < 0.015);
  }
}
