// Street LiDAR scans: the beam patterns, exact geometry without noise, the motion distortion of
// the sweep, pair distances and revisits, determinism across thread counts.
#include <pcl_dgr/synth/synth.h>

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace pcl_dgr::synth;

namespace {

/// One block, a coarse sweep (a few thousand rays per scan): a fraction of a second.
StreetScanParams tinyParams(bool noise = true)
{
  StreetScanParams p;
  p.num_streets = 1;
  p.num_pairs = 8;
  p.lidar = LidarModel::hdl32();
  p.lidar.columns = 360;
  p.noise = noise;
  return p;
}

bool samePoints(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b)
{
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(Eigen::Vector3f)) == 0);
}

/// Share of points (every 7th) within `tol` of the static scene when placed by the drive's pose
/// at firing time `time_of(i)`.
template <typename TimeOf>
double shareOnSurface(const Street& street, const StreetScanParams& p, const DriveScan& ds, const LidarScan& scan,
                      double tol, TimeOf time_of)
{
  int on = 0, n = 0;
  for (std::size_t i = 0; i < scan.points.size(); i += 7) {
    const Eigen::Matrix4d P = drivePose(street, p, ds, time_of(i));
    const Eigen::Vector3d w = (P * scan.points[i].cast<double>().homogeneous()).head<3>();
    on += street.scene.surfaceDistance(w) < tol ? 1 : 0;
    ++n;
  }
  return n ? static_cast<double>(on) / n : 0.0;
}

} // namespace

TEST_CASE("streets: validate() accepts the defaults and rejects bad parameters", "[synth][streets]")
{
  CHECK(validate(StreetScanParams{}).empty());
  StreetScanParams p;
  p.min_distance = 30;
  p.max_distance = 10;
  CHECK(!validate(p).empty());
  p = StreetScanParams{};
  p.min_block = 10;
  CHECK(!validate(p).empty());
  p = StreetScanParams{};
  p.lidar.elevations_deg.clear();
  CHECK(!validate(p).empty());
  p = StreetScanParams{};
  p.revisit_share = 1.5;
  CHECK(!validate(p).empty());
  CHECK_THROWS_AS(generateStreetScans(p, 1), std::invalid_argument);
  CHECK_THROWS_AS(LidarModel::byName("hdl65"), std::invalid_argument);
}

TEST_CASE("streets: the LiDAR models have their beam patterns", "[synth][streets]")
{
  const LidarModel a = LidarModel::hdl64(), b = LidarModel::hdl32(), c = LidarModel::beams128();
  REQUIRE(a.elevations_deg.size() == 64);
  REQUIRE(b.elevations_deg.size() == 32);
  REQUIRE(c.elevations_deg.size() == 128);
  CHECK(a.elevations_deg.front() == Approx(2.0));
  CHECK(a.elevations_deg.back() == Approx(-24.333).margin(1e-3));
  CHECK(b.elevations_deg.front() == Approx(10.667).margin(1e-3));
  CHECK(b.elevations_deg.back() == Approx(-30.667).margin(1e-3));
  CHECK(*std::max_element(c.elevations_deg.begin(), c.elevations_deg.end()) == Approx(15.0));
  CHECK(*std::min_element(c.elevations_deg.begin(), c.elevations_deg.end()) == Approx(-25.0));
  CHECK(LidarModel::byName("128").elevations_deg.size() == 128);
}

TEST_CASE("streets: without noise every return lies on the scene, placed by the pose at its firing time",
          "[synth][streets]")
{
  StreetScanParams p = tinyParams(false);
  p.moving_cars = 0;
  const Street street = makeStreet(p, 3, 0);
  REQUIRE(street.scene.primitives.size() > 100);
  CHECK(street.buildings > 5);
  const std::vector<DriveScan> drive = planDrive(street, p, 3, 0);
  REQUIRE(drive.size() > 50);
  DriveScan ds = drive[drive.size() / 3];
  Scene scene = street.scene;
  scene.build();
  LidarParams lp;
  lp.noise = false;
  lp.dropout = false;
  const LidarScan scan = scanLidar(
      scene, [&](double t) { return drivePose(street, p, ds, ds.time + t); }, p.lidar, lp, 11);
  REQUIRE(scan.points.size() > scan.rays / 3); // the upper beams see the sky
  CHECK(scan.points.size() <= scan.rays);
  for (const Eigen::Vector3f& q : scan.points) {
    REQUIRE(q.norm() >= p.lidar.min_range - 1e-3);
    REQUIRE(q.norm() <= p.lidar.max_range + 1e-3);
  }
  CHECK(shareOnSurface(street, p, ds, scan, 2e-3, [&](std::size_t i) { return ds.time + scan.time[i]; }) > 0.99);
  // Placed by the mid-sweep pose instead, the motion of the car shows: the sweep is distorted by
  // up to speed x period / 2, as a scan that is not de-skewed is.
  REQUIRE(ds.speed > 3);
  CHECK(shareOnSurface(street, p, ds, scan, 2e-3, [&](std::size_t) { return ds.time + p.lidar.period / 2; }) < 0.9);
  double worst = 0;
  for (std::size_t i = 0; i < scan.points.size(); i += 13) {
    const Eigen::Vector3d at_fire =
        (drivePose(street, p, ds, ds.time + scan.time[i]) * scan.points[i].cast<double>().homogeneous()).head<3>();
    const Eigen::Vector3d at_mid = (ds.pose * scan.points[i].cast<double>().homogeneous()).head<3>();
    worst = std::max(worst, (at_fire - at_mid).norm());
  }
  CHECK(worst > 0.5 * ds.speed * p.lidar.period / 2);
  CHECK(worst < 0.2 + ds.speed * p.lidar.period / 2); // plus the heading change on a corner
}

TEST_CASE("streets: pairs are 10-30 m apart with exact ground truth, some of them revisits", "[synth][streets]")
{
  StreetScanParams p = tinyParams(true);
  p.num_pairs = 12;
  p.threads = 2;
  const StreetScanDataset d = generateStreetScans(p, 21);
  REQUIRE(d.pairs.size() == 12);
  REQUIRE(d.distances.size() == d.pairs.size());
  int revisits = 0;
  for (std::size_t i = 0; i < d.pairs.size(); ++i) {
    const FragmentPair& pr = d.pairs[i];
    const Fragment& s = d.scans[pr.source];
    const Fragment& t = d.scans[pr.target];
    REQUIRE(s.scene == t.scene);
    CHECK((pr.transform - t.pose.inverse() * s.pose).cwiseAbs().maxCoeff() < 1e-12);
    const double dist = (s.pose.topRightCorner<3, 1>() - t.pose.topRightCorner<3, 1>()).norm();
    CHECK(dist == Approx(d.distances[i]));
    CHECK(dist >= p.min_distance);
    CHECK(dist <= p.max_distance);
    CHECK((d.revisit[i] == 1) == (s.start_kind != t.start_kind));
    revisits += d.revisit[i];
    CHECK(pr.overlap > 0.0);
    CHECK(pr.overlap <= 1.0);
  }
  CHECK(revisits == static_cast<int>(std::lround(p.revisit_share * 3)) * 4);
  // Scans are sensor frame: the ground lies about sensor_height below the origin.
  for (const Fragment& f : d.scans) {
    std::vector<float> z;
    for (const Eigen::Vector3f& q : f.points)
      if (q.head<2>().norm() > 4 && q.head<2>().norm() < 8)
        z.push_back(q.z());
    REQUIRE(z.size() > 20);
    std::nth_element(z.begin(), z.begin() + z.size() / 10, z.end());
    CHECK(z[z.size() / 10] == Approx(-p.sensor_height).margin(0.25));
  }
}

TEST_CASE("streets: same seed gives identical data, whatever the thread count", "[synth][streets]")
{
  StreetScanParams p = tinyParams(true);
  p.threads = 1;
  const StreetScanDataset a = generateStreetScans(p, 5);
  p.threads = 2;
  const StreetScanDataset b = generateStreetScans(p, 5);
  REQUIRE(a.scans.size() == b.scans.size());
  REQUIRE(!a.scans.empty());
  for (std::size_t i = 0; i < a.scans.size(); ++i) {
    REQUIRE(samePoints(a.scans[i].points, b.scans[i].points));
    REQUIRE(a.scans[i].pose == b.scans[i].pose);
  }
  REQUIRE(a.pairs.size() == b.pairs.size());
  for (std::size_t i = 0; i < a.pairs.size(); ++i) {
    REQUIRE(a.pairs[i].source == b.pairs[i].source);
    REQUIRE(a.pairs[i].transform == b.pairs[i].transform);
    REQUIRE(a.pairs[i].overlap == b.pairs[i].overlap);
  }
  const StreetScanDataset c = generateStreetScans(p, 6);
  CHECK(!samePoints(c.scans.front().points, a.scans.front().points));
}

TEST_CASE("street drives: keyframes in drive order, pairs in the gt.log convention, odometry that drifts",
          "[synth][streets]")
{
  StreetDriveParams p;
  p.base = tinyParams(true);
  p.base.scan_spacing = 10;
  p.odometry_translation_noise = 0;
  p.odometry_rotation_noise_deg = 0;
  const StreetDrive exact = generateStreetDrive(p, 5, 0);
  const int n = static_cast<int>(exact.scans.size());
  REQUIRE(n > 20);
  REQUIRE(exact.odometry.size() == static_cast<std::size_t>(n - 1));
  // The block is generateStreetScans' block 0 of the same seed.
  CHECK(exact.street.length == makeStreet(p.base, 5, 0).length);
  for (int k = 0; k + 1 < n; ++k) {
    CHECK(exact.scans[static_cast<std::size_t>(k)].index == k);
    const Eigen::Matrix4d truth =
        relativeTransform(exact.scans[static_cast<std::size_t>(k + 1)], exact.scans[static_cast<std::size_t>(k)]);
    CHECK((exact.odometry[static_cast<std::size_t>(k)] - truth).cwiseAbs().maxCoeff() < 1e-12);
  }
  int revisits = 0;
  for (std::size_t e = 0; e < exact.pairs.size(); ++e) {
    const FragmentPair& fp = exact.pairs[e];
    REQUIRE(fp.target < fp.source); // i < j, p_i = T_ij p_j
    const Fragment& i = exact.scans[static_cast<std::size_t>(fp.target)];
    const Fragment& j = exact.scans[static_cast<std::size_t>(fp.source)];
    CHECK((i.pose.topRightCorner<3, 1>() - j.pose.topRightCorner<3, 1>()).norm() <= p.pair_max_distance);
    CHECK((i.pose * fp.transform - j.pose).cwiseAbs().maxCoeff() < 1e-9);
    CHECK(exact.revisit[e] == (i.start_kind != j.start_kind ? 1 : 0));
    revisits += exact.revisit[e];
  }
  CHECK(revisits >= 10); // the second lap passes the first one's keyframes

  p.odometry_translation_noise = 0.02;
  p.odometry_rotation_noise_deg = 0.05;
  p.base.threads = 1;
  const StreetDrive a = generateStreetDrive(p, 5, 0);
  p.base.threads = 2;
  const StreetDrive b = generateStreetDrive(p, 5, 0);
  REQUIRE(a.scans.size() == exact.scans.size());
  for (std::size_t k = 0; k < a.scans.size(); ++k)
    REQUIRE(samePoints(a.scans[k].points, b.scans[k].points));
  Eigen::Matrix4d chained = Eigen::Matrix4d::Identity(), truth = Eigen::Matrix4d::Identity();
  for (std::size_t k = 0; k < a.odometry.size(); ++k) {
    REQUIRE(a.odometry[k] == b.odometry[k]);
    chained = chained * a.odometry[k];
    truth = truth * exact.odometry[k];
  }
  CHECK((chained.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm() > 0.5); // it drifts

  p.pair_max_distance = 0;
  CHECK(!validate(p).empty());
  CHECK_THROWS_AS(generateStreetDrive(p, 5, 0), std::invalid_argument);
}
