#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/multiway/dgr_multiway_registration.h>
#include <pcl_dgr/evaluation/trajectory_error.h>
#include <pcl_dgr/evaluation/pose_error.h>
#include <pcl_dgr/synth/street_scan.h>

#include "test_support.h"

#include <pcl/common/transforms.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>

using Multiway = pcl::registration::DGRMultiwayRegistration<pcl::PointXYZ>;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

// The five redkitchen fragments of the shared data, by their index in the benchmark's gt.log.
const std::map<int, std::string> kFragments = {{0, "3dmatch/fragments/7-scenes-redkitchen/cloud_bin_0.ply"},
                                               {1, "3dmatch/fragments/7-scenes-redkitchen/cloud_bin_1.ply"},
                                               {4, "3dmatch/fragments/7-scenes-redkitchen/cloud_bin_4.ply"},
                                               {5, "3dmatch/fragments_voxel0.025/7-scenes-redkitchen/cloud_bin_5.ply"},
                                               {6, "3dmatch/fragments_voxel0.025/7-scenes-redkitchen/cloud_bin_6.ply"}};

Cloud::Ptr randomScatter(std::size_t n, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 3.0f);
  auto cloud = pcl::make_shared<Cloud>();
  for (std::size_t k = 0; k < n; ++k)
    cloud->push_back(pcl::PointXYZ(u(rng), u(rng), u(rng)));
  return cloud;
}

} // namespace

TEST_CASE("multi-way registration: every ground-truth pair of the redkitchen fragments, moved clouds",
          "[multiway][real]")
{
  std::vector<int> ids;
  Multiway multiway;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), shift(-3.0, 3.0);
  std::vector<Eigen::Matrix4d> motions;
  for (const auto& [id, file] : kFragments) {
    auto cloud = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pcl_dgr_test::dataFile(file));
    // Each fragment is moved before it is added, as a user's cloud arrives in any frame.
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(angle(rng), Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    M.topRightCorner<3, 1>() = Eigen::Vector3d(shift(rng), shift(rng), shift(rng));
    auto moved = pcl::make_shared<Cloud>();
    pcl::transformPointCloud(*cloud, *moved, M.cast<float>());
    motions.push_back(M);
    ids.push_back(id);
    multiway.addPointCloud(moved);
  }
  REQUIRE(multiway.candidatePairs().size() == 10);
  REQUIRE(multiway.compute());
  const auto& poses = multiway.getPoses();
  REQUIRE(poses.size() == 5);
  CHECK(poses[0].isApprox(Eigen::Matrix4d::Identity(), 1e-9));

  int checked = 0;
  for (const char* log : {"3dmatch/benchmarks/3DMatch/7-scenes-redkitchen/gt.log",
                          "3dmatch/benchmarks/3DLoMatch/7-scenes-redkitchen/gt.log"}) {
    for (const pcl_dgr::io::GtLogEntry& e : pcl_dgr::io::readGtLog(pcl_dgr_test::dataFile(log))) {
      const auto a = std::find(ids.begin(), ids.end(), e.i), b = std::find(ids.begin(), ids.end(), e.j);
      if (a == ids.end() || b == ids.end())
        continue;
      const std::size_t i = static_cast<std::size_t>(a - ids.begin()), j = static_cast<std::size_t>(b - ids.begin());
      // Relative pose of the original clouds: undo the motions around the estimate.
      const Eigen::Matrix4d estimate = motions[i].inverse() * poses[i].inverse() * poses[j] * motions[j];
      INFO("pair " << e.i << " " << e.j);
      CHECK(pcl_dgr_test::rotationErrorDeg(estimate, e.transform) < 15.0);
      CHECK(pcl_dgr_test::translationError(estimate, e.transform) < 0.30);
      ++checked;
    }
  }
  CHECK(checked == 10);
  int kept = 0;
  for (const auto& edge : multiway.getEdges())
    kept += edge.kept ? 1 : 0;
  CHECK(kept >= 4); // at least a spanning tree
}

TEST_CASE("multi-way registration: a fragment of another scene is reported, not placed", "[multiway][real]")
{
  Multiway multiway;
  for (int id : {0, 1, 4})
    multiway.addPointCloud(pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pcl_dgr_test::dataFile(kFragments.at(id))));
  multiway.addPointCloud(randomScatter(20000, 3));
  CHECK_FALSE(multiway.compute());
  const auto& result = multiway.getResult();
  REQUIRE(result.placed.size() == 4);
  CHECK(result.placed[0]);
  CHECK(result.placed[1]);
  CHECK(result.placed[2]);
  CHECK_FALSE(result.placed[3]);
  CHECK(result.message.find("3 not placed") != std::string::npos);
  CHECK(std::isnan(multiway.getPoses()[3](0, 0)));
  CHECK_FALSE(std::isnan(multiway.getPoses()[1](0, 0)));
}

TEST_CASE("multi-way registration: bad inputs get a clear error", "[multiway]")
{
  Multiway multiway;
  CHECK_FALSE(multiway.compute());
  CHECK(multiway.getResult().message.find("at least two clouds") != std::string::npos);
  multiway.addPointCloud(randomScatter(500, 1));
  CHECK_FALSE(multiway.compute());
  CHECK(multiway.getResult().message.find("at least two clouds") != std::string::npos);

  multiway.addPointCloud(pcl::make_shared<Cloud>());
  CHECK_FALSE(multiway.compute());
  CHECK(multiway.getResult().message.find("cloud 1 is empty") != std::string::npos);
  CHECK(multiway.getPoses().empty());

  multiway.clear();
  multiway.addPointCloud(randomScatter(500, 1));
  auto nan_cloud = pcl::make_shared<Cloud>();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  nan_cloud->push_back(pcl::PointXYZ(nan, nan, nan));
  multiway.addPointCloud(nan_cloud);
  CHECK_FALSE(multiway.compute());
  CHECK(multiway.getResult().message.find("no finite point") != std::string::npos);

  multiway.clear();
  multiway.addPointCloud(randomScatter(500, 1));
  multiway.addPointCloud(randomScatter(500, 2));
  multiway.addOdometryEdge(0, 7, Eigen::Matrix4d::Identity());
  CHECK_FALSE(multiway.compute());
  CHECK(multiway.getResult().message.find("odometry edge (0, 7)") != std::string::npos);

  multiway.clear();
  multiway.addPointCloud(randomScatter(500, 1));
  multiway.addPointCloud(randomScatter(500, 2));
  pcl::registration::DGRMultiwayParameters p;
  p.graph.max_correspondence_distance = 0.2; // follows information_distance_factor x voxel
  multiway.setParameters(p);
  CHECK_FALSE(multiway.compute());
  CHECK(multiway.getResult().message.find("information_distance_factor") != std::string::npos);

  for (const double scale : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    pcl::registration::DGRMultiwayParameters q;
    q.odometry_refinement.enabled = true;
    q.odometry_refinement.information_scale = scale;
    multiway.setParameters(q);
    CHECK_FALSE(multiway.compute());
    CHECK(multiway.getResult().message.find("information_scale") != std::string::npos);
  }
}

TEST_CASE("multi-way registration: the candidate pairs follow the policy", "[multiway]")
{
  Multiway multiway;
  for (int k = 0; k < 10; ++k)
    multiway.addPointCloud(randomScatter(10, static_cast<unsigned>(k)));
  CHECK(multiway.candidatePairs().size() == 45);
  auto p = multiway.getParameters();
  p.pairs.all_pairs_up_to = 5;
  p.pairs.sequence_window = 2;
  p.pairs.loop_candidates = 0;
  multiway.setParameters(p);
  CHECK(multiway.candidatePairs().size() == 9 + 8);
  multiway.addOdometryEdge(0, 1, Eigen::Matrix4d::Identity());
  CHECK(multiway.candidatePairs().size() == 16); // a pair with odometry is not registered
}

TEST_CASE("multi-way registration: odometry candidates are the nearest fragments under the odometry", "[multiway]")
{
  // Twelve fragments on a circle of radius 10 m, 30 deg apart: the odometry chain comes back to
  // fragment 0 after twelve steps, so fragment 11 is next to fragment 0 although far in order.
  Multiway multiway;
  for (int k = 0; k < 12; ++k)
    multiway.addPointCloud(randomScatter(10, static_cast<unsigned>(k)));
  const double step = 3.14159265358979 / 6;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity(); // maps k + 1 into k: turn by step, move along the chord
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(step, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(10 * std::sin(step), 10 * (1 - std::cos(step)), 0);
  for (int k = 0; k + 1 < 12; ++k)
    multiway.addOdometryEdge(k, k + 1, T);
  auto p = multiway.getParameters();
  p.pairs.all_pairs_up_to = 0;
  p.pairs.sequence_window = 1;
  p.pairs.loop_candidates = 0;
  multiway.setParameters(p);
  CHECK(multiway.candidatePairs().empty()); // the window's pairs are all odometry
  p.pairs.odometry_candidates = 1;
  p.pairs.odometry_radius = 6.0; // neighbours on the circle are 5.2 m apart, the next ones 10 m
  multiway.setParameters(p);
  const auto pairs = multiway.candidatePairs();
  REQUIRE(pairs.size() == 1);
  CHECK(pairs[0] == std::make_pair(0, 11));
  p.pairs.odometry_radius = 11.0;
  multiway.setParameters(p);
  for (const auto& [i, j] : multiway.candidatePairs())
    CHECK(j - i > 1);
  CHECK(multiway.candidatePairs().size() >= 6);
}

TEST_CASE("multi-way registration: a LiDAR drive's loop closures take out the odometry's drift",
          "[multiway][synthetic]")
{
  // One small block driven around twice (the second lap reversed, in the other lane) by an
  // HDL-32E, a keyframe every 12 m, with a drifting odometry between keyframes.
  pcl_dgr::synth::StreetDriveParams drive_params;
  drive_params.base.min_block = 40;
  drive_params.base.max_block = 60;
  drive_params.base.scan_spacing = 12;
  drive_params.base.lidar = pcl_dgr::synth::LidarModel::hdl32();
  drive_params.odometry_translation_noise = 0.03;
  drive_params.odometry_rotation_noise_deg = 0.1;
  const pcl_dgr::synth::StreetDrive drive = pcl_dgr::synth::generateStreetDrive(drive_params, 31, 0);
  const int n = static_cast<int>(drive.scans.size());
  REQUIRE(n >= 20);

  Multiway multiway;
  std::vector<Eigen::Matrix4d> truth, odometry(1, Eigen::Matrix4d::Identity());
  for (int k = 0; k < n; ++k) {
    auto cloud = pcl::make_shared<Cloud>();
    for (const Eigen::Vector3f& q : drive.scans[static_cast<std::size_t>(k)].points)
      cloud->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
    multiway.addPointCloud(cloud);
    truth.push_back(pcl_dgr::synth::relativeTransform(drive.scans[static_cast<std::size_t>(k)], drive.scans[0]));
    if (k + 1 < n) {
      multiway.addOdometryEdge(k, k + 1, drive.odometry[static_cast<std::size_t>(k)]);
      odometry.push_back(odometry.back() * drive.odometry[static_cast<std::size_t>(k)]);
    }
  }
  auto p = multiway.getParameters();
  p.pairwise = p.pairwiseFrom(pcl_dgr::DGRParameters::outdoor());
  p.pairwise.seed = 3;
  p.pairs.all_pairs_up_to = 0;
  p.pairs.sequence_window = 1;
  p.pairs.loop_candidates = 0;
  p.pairs.odometry_candidates = 3;
  p.odometry_refinement.enabled = true;
  multiway.setParameters(p);
  REQUIRE(multiway.compute());
  int registered_steps = 0, kept_steps = 0; // the odometry's pairs, registered beside it
  for (const auto& e : multiway.getEdges())
    if (e.registered && std::abs(e.i - e.j) == 1) {
      ++registered_steps;
      kept_steps += e.kept ? 1 : 0;
    }
  CHECK(registered_steps == n - 1);
  CHECK(kept_steps >= (n - 1) / 4); // 12 m apart on an HDL-32E: not every step converges

  const std::vector<char> all(static_cast<std::size_t>(n), 1);
  const double drifted = pcl_dgr::evaluation::absoluteTrajectoryError(odometry, truth, all).rmse;
  const double closed = pcl_dgr::evaluation::absoluteTrajectoryError(multiway.getPoses(), truth, all).rmse;
  INFO("ATE: odometry " << drifted << " m, with loop closures " << closed << " m");
  CHECK(drifted > 1.0);
  CHECK(closed < drifted / 3);
  int loops_kept = 0;
  for (const auto& e : multiway.getEdges()) {
    if (!e.registered || !e.kept)
      continue;
    const Eigen::Matrix4d T = truth[static_cast<std::size_t>(e.i)].inverse() * truth[static_cast<std::size_t>(e.j)];
    CHECK(pcl_dgr::evaluation::SuccessRule::kitti().accepts(pcl_dgr::evaluation::poseError(e.transformation, T)));
    const bool across_laps =
        drive.scans[static_cast<std::size_t>(e.i)].start_kind != drive.scans[static_cast<std::size_t>(e.j)].start_kind;
    loops_kept += across_laps ? 1 : 0;
  }
  CHECK(loops_kept >= 5);
}

TEST_CASE("multi-way registration: the thread count does not change the poses", "[multiway][real]")
{
  std::vector<Eigen::Matrix4d> poses[2];
  for (int run = 0; run < 2; ++run) {
    Multiway multiway;
    auto p = multiway.getParameters();
    p.pairwise.threads = run + 1;
    p.pairwise.seed = 11;
    multiway.setParameters(p);
    for (int id : {0, 1, 4})
      multiway.addPointCloud(pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pcl_dgr_test::dataFile(kFragments.at(id))));
    REQUIRE(multiway.compute());
    poses[run] = multiway.getPoses();
  }
  for (std::size_t k = 0; k < poses[0].size(); ++k)
    CHECK((poses[0][k] - poses[1][k]).cwiseAbs().maxCoeff() < 1e-6);
}
