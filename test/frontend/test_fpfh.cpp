// The FPFH front end: equal to PCL's descriptor, and independent of the frame a cloud is given in.
#include "test_support.h"

#include <pcl_dgr/core/random.h>
#include <pcl_dgr/frontend/fpfh_features.h>
#include <pcl_dgr/frontend/front_end.h>
#include <pcl_dgr/frontend/radius_neighbourhoods.h>
#include <pcl_dgr/frontend/surface_normals.h>
#include <pcl_dgr/frontend/voxel_downsample.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/synth/synth.h>

#include <pcl/common/transforms.h>
#include <pcl/features/fpfh.h>
#include <pcl/features/normal_3d.h>
#include <pcl/features/pfh_tools.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>

using namespace pcl_dgr::frontend;
using Cloud = pcl::PointCloud<pcl::PointXYZ>;

namespace {

Cloud::Ptr voxelised(const std::string& relative, double voxel)
{
  const auto full = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pcl_dgr_test::dataFile(relative));
  return pcl::make_shared<Cloud>(*full, voxelDownsampleIndices(*full, voxel));
}

std::vector<Eigen::Vector3f> pointsOf(const Cloud& c)
{
  std::vector<Eigen::Vector3f> p(c.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    p[i] = c[i].getVector3fMap();
  return p;
}

// A rotation uniform over SO(3) and a translation of up to 5 m per axis.
Eigen::Matrix4f seededMotion(std::uint64_t seed)
{
  pcl_dgr::core::CounterRng rng(seed, 5);
  auto gauss = [&]() {
    const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  };
  Eigen::Quaterniond q(gauss(), gauss(), gauss(), gauss());
  q.normalize();
  Eigen::Matrix4f M = Eigen::Matrix4f::Identity();
  M.topLeftCorner<3, 3>() = q.toRotationMatrix().cast<float>();
  for (int d = 0; d < 3; ++d)
    M(d, 3) = static_cast<float>(5.0 * (2.0 * rng.uniform() - 1.0));
  return M;
}

// L1 difference of two FPFH rows (each summing to 300) that counts as float noise.
constexpr double kFloatNoiseL1 = 0.5;

struct RowDifference {
  double max_l1 = 0.0;
  double share_within = 0.0; // rows whose L1 difference is at most the tolerance
};

RowDifference compareRows(const FeatureMatrix& a, const FeatureMatrix& b, const std::vector<char>& use,
                          double tolerance)
{
  RowDifference d;
  std::size_t used = 0, within = 0;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    if (!use[static_cast<std::size_t>(i)])
      continue;
    const double l1 = (a.row(i) - b.row(i)).cwiseAbs().sum();
    d.max_l1 = std::max(d.max_l1, l1);
    ++used;
    within += l1 <= tolerance ? 1 : 0;
  }
  d.share_within = used ? static_cast<double>(within) / used : 0.0;
  return d;
}

} // namespace

TEST_CASE("RadiusNeighbourhoods finds exactly the points within the radius, the inner ones first", "[frontend]")
{
  std::mt19937 gen(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Eigen::Vector3f> pts(2000);
  for (auto& p : pts)
    p = Eigen::Vector3f(u(gen), u(gen), 0.3f * u(gen));
  pts[17] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  const RadiusNeighbourhoods nb(pts, 0.2f, 0.08f);
  REQUIRE(nb.numPoints() == pts.size());
  CHECK(nb.size(17) == 0);
  for (std::size_t i = 0; i < pts.size(); i += 37) {
    if (i == 17)
      continue;
    std::vector<int> expected, inner;
    for (std::size_t j = 0; j < pts.size(); ++j) {
      const float d2 = (pts[j] - pts[i]).squaredNorm();
      if (d2 <= 0.2f * 0.2f)
        expected.push_back(static_cast<int>(j));
      if (d2 <= 0.08f * 0.08f)
        inner.push_back(static_cast<int>(j));
    }
    std::vector<int> got(nb.indices(i), nb.indices(i) + nb.size(i));
    std::vector<int> got_inner(nb.indices(i), nb.indices(i) + nb.innerSize(i));
    for (int m = 0; m < nb.size(i); ++m)
      CHECK(nb.squaredDistances(i)[m] == Approx((pts[static_cast<std::size_t>(got[m])] - pts[i]).squaredNorm()));
    std::sort(got.begin(), got.end());
    std::sort(got_inner.begin(), got_inner.end());
    CHECK(got == expected);
    CHECK(got_inner == inner);
  }
  CHECK_THROWS_AS(RadiusNeighbourhoods(pts, 0.1f, 0.2f), std::invalid_argument);
}

TEST_CASE("Normals and FPFH equal PCL's NormalEstimation and FPFHEstimation on a real scan", "[frontend][real]")
{
  const double v = 0.05;
  const Cloud::Ptr cloud = voxelised("3dmatch/fragments/7-scenes-redkitchen/cloud_bin_0.ply", v);
  REQUIRE(cloud->size() > 4000);
  auto pcl_normals = pcl::make_shared<pcl::PointCloud<pcl::Normal>>();
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(cloud);
  ne.setRadiusSearch(2 * v);
  ne.compute(*pcl_normals);
  pcl::PointCloud<pcl::FPFHSignature33> pcl_fpfh;
  pcl::FPFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> fe;
  fe.setInputCloud(cloud);
  fe.setInputNormals(pcl_normals);
  fe.setRadiusSearch(5 * v);
  fe.compute(pcl_fpfh);

  const std::vector<Eigen::Vector3f> pts = pointsOf(*cloud);
  const RadiusNeighbourhoods nb(pts, static_cast<float>(5 * v), static_cast<float>(2 * v));
  // Normals: the same lines (our sign carries no meaning) to a small fraction of a degree.
  const std::vector<Eigen::Vector3f> own = estimateNormals(pts, nb);
  double worst_deg = 0.0;
  std::vector<Eigen::Vector3f> given(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    given[i] = (*pcl_normals)[i].getNormalVector3fMap();
    REQUIRE(own[i].allFinite() == given[i].allFinite());
    if (own[i].allFinite())
      worst_deg = std::max(worst_deg, std::acos(std::min(1.0f, std::abs(own[i].dot(given[i])))) * 180.0 / M_PI);
  }
  CHECK(worst_deg < 0.1);

  // FPFH from PCL's normals. PCL bins a neighbour without a normal (NaN features) into bin 0; we
  // leave it out, so rows within two radii of such a point are not compared.
  std::vector<char> valid;
  const FeatureMatrix ours = fpfhDescriptors(pts, given, nb, false, &valid);
  FeatureMatrix theirs(static_cast<Eigen::Index>(pts.size()), 33);
  std::vector<char> compare(pts.size(), 1);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    std::copy_n(pcl_fpfh[i].histogram, 33, theirs.row(static_cast<Eigen::Index>(i)).data());
    compare[i] = valid[i] && theirs.row(static_cast<Eigen::Index>(i)).allFinite();
    for (int m = 0; m < nb.size(i) && compare[i]; ++m) {
      const std::size_t j = static_cast<std::size_t>(nb.indices(i)[m]);
      for (int q = 0; q < nb.size(j) && compare[i]; ++q)
        compare[i] = given[static_cast<std::size_t>(nb.indices(j)[q])].allFinite();
    }
  }
  CHECK(std::count(compare.begin(), compare.end(), 1) > static_cast<long>(0.8 * pts.size()));
  // Each row sums to 300; a pair on a bin boundary moves 100/(k-1) between bins.
  const RowDifference d = compareRows(ours, theirs, compare, 1.0);
  INFO("max L1 " << d.max_l1 << ", rows within 1.0: " << d.share_within);
  CHECK(d.share_within > 0.995);
  CHECK(d.max_l1 < 10.0);
}

TEST_CASE("Frame-free FPFH does not change when the cloud is moved; origin-oriented FPFH does", "[frontend][real]")
{
  const double v = 0.05;
  const Cloud::Ptr cloud = voxelised("3dmatch/fragments/7-scenes-redkitchen/cloud_bin_1.ply", v);
  FpfhOptions frame_free = FpfhOptions::forVoxelSize(v);
  FpfhOptions origin = frame_free;
  origin.orientation = NormalOrientation::SensorOrigin;
  std::vector<char> valid, valid_origin;
  FeatureMatrix reference, reference_origin;
  computeFpfh<pcl::PointXYZ>(cloud, frame_free, &valid, &reference);
  computeFpfh<pcl::PointXYZ>(cloud, origin, &valid_origin, &reference_origin);
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    // The same voxel points in another frame (no new voxelisation): any difference is the front end's.
    const Eigen::Matrix4f M = seededMotion(seed);
    auto moved = pcl::make_shared<Cloud>();
    pcl::transformPointCloud(*cloud, *moved, M);
    std::vector<char> moved_valid;
    FeatureMatrix moved_desc, moved_origin;
    computeFpfh<pcl::PointXYZ>(moved, frame_free, &moved_valid, &moved_desc);
    computeFpfh<pcl::PointXYZ>(moved, origin, nullptr, &moved_origin);
    CHECK(moved_valid == valid);
    // Rows sum to 300. Float rounding of the moved coordinates (1e-6 m) moves a pair feature across
    // a bin edge now and then, shifting 100/(k-1) of an SPFH between neighbouring bins, which its
    // neighbours' rows inherit at their weight 1/d^2 (a neighbour 6 mm away dominates): that is the
    // float noise of a histogram descriptor, and what PCL's FPFH does too.
    const RowDifference d = compareRows(reference, moved_desc, valid, kFloatNoiseL1);
    INFO("motion " << seed << ": max L1 " << d.max_l1 << ", rows within float noise " << d.share_within);
    CHECK(d.share_within > 0.98);
    CHECK(d.max_l1 < 15.0);
    const RowDifference o = compareRows(reference_origin, moved_origin, valid_origin, kFloatNoiseL1);
    CHECK(o.share_within < 0.5);
    // PCL's convention is right when the viewpoint moves with the cloud.
    moved->sensor_origin_.head<3>() =
        M.topLeftCorner<3, 3>() * cloud->sensor_origin_.head<3>() + M.topRightCorner<3, 1>();
    computeFpfh<pcl::PointXYZ>(moved, origin, nullptr, &moved_origin);
    CHECK(compareRows(reference_origin, moved_origin, valid_origin, kFloatNoiseL1).share_within > 0.99);
  }
}

TEST_CASE("Across synthetic rooms and overlaps, the front end's correspondences do not depend on the frame",
          "[frontend][synth]")
{
  pcl_dgr::synth::DatasetParams p;
  p.num_scenes = 5;
  p.fragments_per_scene = 4;
  p.frames_per_fragment = 6;
  p.num_pairs = 10;
  p.min_overlap = 0.1;
  p.max_overlap = 0.9;
  p.bin_width = 0.2;
  p.camera = pcl_dgr::synth::CameraIntrinsics::kinect(160, 120);
  p.fusion.voxel_size = 0.012;
  const pcl_dgr::synth::Dataset data = pcl_dgr::synth::generateDataset(p, 8080);
  REQUIRE(data.pairs.size() >= 8);
  const FrontEndOptions fe;
  auto cloudOf = [&](int f) {
    auto c = pcl::make_shared<Cloud>();
    for (const Eigen::Vector3f& q : data.fragments[static_cast<std::size_t>(f)].points)
      c->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
    return pcl::make_shared<Cloud>(*c, voxelDownsampleIndices(*c, fe.voxel_size));
  };
  std::size_t scenes_seen = 0;
  std::vector<int> seen(static_cast<std::size_t>(p.num_scenes), 0);
  for (std::size_t k = 0; k < data.pairs.size(); ++k) {
    const auto& pair = data.pairs[k];
    const Cloud::Ptr src = cloudOf(pair.source), tgt = cloudOf(pair.target);
    const int scene = data.fragments[static_cast<std::size_t>(pair.source)].scene;
    scenes_seen += seen[static_cast<std::size_t>(scene)]++ == 0 ? 1 : 0;
    std::vector<char> sv, tv, mv;
    FeatureMatrix sd, td, md;
    computeFpfh<pcl::PointXYZ>(src, fe.fpfh(), &sv, &sd);
    computeFpfh<pcl::PointXYZ>(tgt, fe.fpfh(), &tv, &td);
    auto moved = pcl::make_shared<Cloud>();
    pcl::transformPointCloud(*src, *moved, seededMotion(100 + k));
    computeFpfh<pcl::PointXYZ>(moved, fe.fpfh(), &mv, &md);
    CHECK(mv == sv);
    CHECK(compareRows(sd, md, sv, kFloatNoiseL1).share_within > 0.96);
    const FeatureMatches a = matchFeatures(sd, td, &sv, &tv), b = matchFeatures(md, td, &mv, &tv);
    REQUIRE(a.size() == b.size());
    std::size_t same = 0;
    for (std::size_t m = 0; m < a.size(); ++m)
      same += a.source[m] == b.source[m] && a.target[m] == b.target[m] ? 1 : 0;
    INFO("pair " << k << " (overlap " << pair.overlap << "): " << same << " of " << a.size() << " matches identical");
    CHECK(static_cast<double>(same) >= 0.98 * a.size());
  }
  CHECK(scenes_seen >= 3);
}

TEST_CASE("The theta bin without atan2 is atan2's bin except within rounding of a bin edge", "[frontend]")
{
  std::mt19937 gen(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const double width = 2.0 * M_PI / 11.0;
  int differ = 0, compared = 0;
  auto check = [&](float y, float x) {
    const float theta = std::atan2(y, x);
    const int expected = std::clamp(
        static_cast<int>(std::floor((theta + static_cast<float>(M_PI)) * static_cast<float>(11.0 / (2.0 * M_PI)))), 0,
        10);
    const int got = fpfhThetaBin(y, x);
    ++compared;
    if (got != expected) {
      ++differ;
      // Only where atan2 itself lies within float rounding of an edge.
      const double position = (static_cast<double>(theta) + M_PI) / width;
      INFO("y " << y << " x " << x << " bin " << got << " vs " << expected);
      CHECK(std::abs(position - std::round(position)) < 1e-5);
      CHECK(std::abs(got - expected) == 1);
    }
  };
  for (int i = 0; i < 200000; ++i)
    check(u(gen), u(gen));
  // The edges themselves, the axes and both signs of zero.
  for (int b = 0; b <= 11; ++b) {
    const double angle = -M_PI + b * width;
    for (double eps : {-1e-4, 0.0, 1e-4})
      check(static_cast<float>(std::sin(angle + eps)), static_cast<float>(std::cos(angle + eps)));
  }
  check(0.0f, -1.0f);
  check(-0.0f, -1.0f);
  check(0.0f, 1.0f);
  check(1.0f, 0.0f);
  check(-1.0f, 0.0f);
  CHECK(fpfhThetaBin(0.0f, -1.0f) == 10); // atan2(+0, -1) = pi, clamped into the last bin
  CHECK(fpfhThetaBin(-0.0f, -1.0f) == 0); // atan2(-0, -1) = -pi
  CHECK(differ <= compared / 10000);
}

TEST_CASE("fpfhPairFeatures equals PCL's computePairFeatures", "[frontend]")
{
  std::mt19937 gen(13);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  int compared = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3f p1(u(gen), u(gen), u(gen)), p2(u(gen), u(gen), u(gen));
    const Eigen::Vector3f n1 = Eigen::Vector3f(u(gen), u(gen), u(gen)).normalized();
    const Eigen::Vector3f n2 = Eigen::Vector3f(u(gen), u(gen), u(gen)).normalized();
    float f1, f2, f3, f4;
    fpfhPairFeatures(p1, n1, p2, n2, false, f1, f2, f3);
    float g1, g2, g3;
    REQUIRE(pcl::computePairFeatures(
        Eigen::Vector4f(p1.x(), p1.y(), p1.z(), 0.0f), Eigen::Vector4f(n1.x(), n1.y(), n1.z(), 0.0f),
        Eigen::Vector4f(p2.x(), p2.y(), p2.z(), 0.0f), Eigen::Vector4f(n2.x(), n2.y(), n2.z(), 0.0f), g1, g2, g3, f4));
    CHECK(f1 == Approx(g1).margin(1e-4));
    CHECK(f2 == Approx(g2).margin(1e-4));
    CHECK(f3 == Approx(g3).margin(1e-4));
    ++compared;
  }
  CHECK(compared == 20000);
  float f1, f2, f3;
  fpfhPairFeatures(Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitZ(), Eigen::Vector3f::Zero(), Eigen::Vector3f::UnitX(),
                   false, f1, f2, f3);
  CHECK((f1 == 0.0f && f2 == 0.0f && f3 == 0.0f)); // coincident points: PCL's zeros
}
