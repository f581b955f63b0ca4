// The feature front end: DGR's voxelisation and exact feature matching.
#include "test_support.h"

#include <pcl_dgr/frontend/feature_matching.h>
#include <pcl_dgr/frontend/fpfh_features.h>
#include <pcl_dgr/frontend/nearest_descriptor.h>
#include <pcl_dgr/frontend/voxel_downsample.h>
#include <pcl_dgr/io/point_cloud_io.h>

#include <pcl/point_types.h>

#include <limits>
#include <random>
#include <set>
#include <tuple>

using namespace pcl_dgr::frontend;

TEST_CASE("voxel downsampling keeps the first point of each voxel, in input order", "[frontend]")
{
  pcl::PointCloud<pcl::PointXYZ> c;
  c.push_back(pcl::PointXYZ(0.12f, 0.0f, 0.0f));   // voxel (1,0,0) first
  c.push_back(pcl::PointXYZ(0.01f, 0.02f, 0.03f)); // voxel (0,0,0) first
  c.push_back(pcl::PointXYZ(0.15f, 0.05f, 0.05f)); // voxel (1,0,0) again
  c.push_back(pcl::PointXYZ(-0.01f, 0.0f, 0.0f));  // voxel (-1,0,0): floor, not truncation
  c.push_back(pcl::PointXYZ(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f));
  c.push_back(pcl::PointXYZ(0.05f, 0.05f, 0.05f)); // voxel (0,0,0) again
  const pcl::Indices keep = voxelDownsampleIndices(c, 0.1);
  REQUIRE(keep.size() == 3);
  CHECK(keep[0] == 0);
  CHECK(keep[1] == 1);
  CHECK(keep[2] == 3);
  CHECK_THROWS(voxelDownsampleIndices(c, 0.0));
  // Idempotent: downsampling a downsampled cloud keeps everything.
  pcl::PointCloud<pcl::PointXYZ> once(c, keep);
  CHECK(voxelDownsampleIndices(once, 0.1).size() == once.size());
}

TEST_CASE("voxel downsampling in blocks equals the serial first-point rule on a large cloud", "[frontend]")
{
  // 300k points (several blocks), voxels repeating across block boundaries, NaNs sprinkled in.
  std::mt19937 gen(11);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  pcl::PointCloud<pcl::PointXYZ> c;
  for (int i = 0; i < 300000; ++i)
    c.push_back(i % 97 == 0 ? pcl::PointXYZ(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f)
                            : pcl::PointXYZ(u(gen), u(gen), u(gen)));
  const double v = 0.05;
  pcl::Indices expected;
  std::set<std::tuple<int, int, int>> seen;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const auto& p = c[i];
    if (!std::isfinite(p.x))
      continue;
    const auto key =
        std::make_tuple(static_cast<int>(std::floor(double(p.x) / v)), static_cast<int>(std::floor(double(p.y) / v)),
                        static_cast<int>(std::floor(double(p.z) / v)));
    if (seen.insert(key).second)
      expected.push_back(static_cast<pcl::index_t>(i));
  }
  CHECK(voxelDownsampleIndices(c, v) == expected);
  // The first point beyond the grid is the one reported, whichever block finds it.
  c[250000].x = 1e30f;
  c[70000].y = -1e30f;
  try {
    voxelDownsampleIndices(c, v);
    FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    CHECK(std::string(e.what()).find("point 70000 ") != std::string::npos);
  }
}

TEST_CASE("feature matching returns the exact nearest neighbour, optionally mutual", "[frontend]")
{
  std::mt19937 gen(3);
  std::uniform_real_distribution<float> u(0.0f, 100.0f);
  FeatureMatrix a(300, 33), b(400, 33);
  for (Eigen::Index i = 0; i < a.size(); ++i)
    a.data()[i] = u(gen);
  for (Eigen::Index i = 0; i < b.size(); ++i)
    b.data()[i] = u(gen);
  std::vector<char> valid_a(300, 1);
  valid_a[7] = 0;
  const FeatureMatches m = matchFeatures(a, b, &valid_a, nullptr);
  REQUIRE(m.size() == 299);
  for (std::size_t k = 0; k < m.size(); ++k) {
    CHECK(m.source[k] != 7);
    Eigen::Index best;
    (b.rowwise() - a.row(m.source[k])).rowwise().squaredNorm().minCoeff(&best);
    CHECK(m.target[k] == best);
  }
  MatchOptions mutual;
  mutual.mutual = true;
  const FeatureMatches mm = matchFeatures(a, b, nullptr, nullptr, mutual);
  CHECK(mm.size() < 300);
  for (std::size_t k = 0; k < mm.size(); ++k) {
    Eigen::Index back;
    (a.rowwise() - b.row(mm.target[k])).rowwise().squaredNorm().minCoeff(&back);
    CHECK(mm.source[k] == back);
  }
  CHECK_THROWS(matchFeatures(a, FeatureMatrix(10, 5)));
  // The k-d tree search is exact too: same matches as brute force.
  MatchOptions tree;
  tree.search = MatchSearch::KdTree;
  const FeatureMatches mt = matchFeatures(a, b, &valid_a, nullptr, tree);
  CHECK(mt.target == m.target);
  // The approximate tree keeps FLANN's bound: squared distance within (1 + eps) of the nearest,
  // and with eps 0 it is the exact search.
  MatchOptions approximate;
  approximate.search = MatchSearch::ApproximateKdTree;
  approximate.approximate_eps = 0.0f;
  CHECK(matchFeatures(a, b, &valid_a, nullptr, approximate).target == m.target);
  approximate.approximate_eps = 2.0f;
  const FeatureMatches ma = matchFeatures(a, b, &valid_a, nullptr, approximate);
  REQUIRE(ma.size() == m.size());
  int differ = 0;
  for (std::size_t k = 0; k < ma.size(); ++k) {
    CHECK(ma.source[k] == m.source[k]);
    CHECK(ma.squared_distance[k] <= 3.0f * m.squared_distance[k] * (1.0f + 1e-5f));
    differ += ma.target[k] != m.target[k] ? 1 : 0;
  }
  INFO("approximate matches that are not the nearest: " << differ);
  CHECK(matchFeatures(a, b, &valid_a, nullptr, approximate).target == ma.target); // deterministic
  // The portable kernel agrees with the SIMD one.
  std::vector<int> simd(300), portable(300);
  nearestDescriptorRows(a.data(), 300, b.data(), 400, 33, simd.data(), true);
  nearestDescriptorRows(a.data(), 300, b.data(), 400, 33, portable.data(), false);
  CHECK(simd == portable);
  INFO("SIMD path: " << nearestDescriptorIsa());
}

TEST_CASE("FPFH on a real fragment: one descriptor per point, invalid ones flagged", "[frontend][real]")
{
  const auto full = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(
      pcl_dgr_test::dataFile("3dmatch/fragments/7-scenes-redkitchen/cloud_bin_0.ply"));
  const pcl::Indices keep = voxelDownsampleIndices(*full, 0.05);
  CHECK(keep.size() > 4000); // ~5.2k voxels at 5 cm
  CHECK(keep.size() < 6000);
  auto voxels = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(*full, keep);
  voxels->push_back(pcl::PointXYZ(50.0f, 50.0f, 50.0f)); // an isolated point gets no valid FPFH
  std::vector<char> valid;
  const auto f = computeFpfh<pcl::PointXYZ>(voxels, FpfhOptions::forVoxelSize(0.05), &valid);
  REQUIRE(f->size() == voxels->size());
  CHECK_FALSE(valid.back());
  CHECK(std::count(valid.begin(), valid.end(), 1) > static_cast<long>(0.95 * voxels->size()));
  std::vector<char> valid2;
  const FeatureMatrix m = toFeatureMatrix(*f, &valid2);
  CHECK(m.cols() == 33);
  CHECK(valid2 == valid);
}

TEST_CASE("The pruned descriptor search gives the brute-force answers on real FPFH, ties included", "[frontend][real]")
{
  // Two redkitchen fragments at 5 cm (about 5k descriptors each). B gets exact duplicates of some
  // of its own rows (ties: the lower index must win wherever the blocks are visited from) and of
  // some rows of A (distance 0).
  auto describe = [](const std::string& file) {
    const auto full = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pcl_dgr_test::dataFile(file));
    auto voxels = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(*full, voxelDownsampleIndices(*full, 0.05));
    std::vector<char> valid;
    FeatureMatrix m;
    computeFpfh<pcl::PointXYZ>(voxels, FpfhOptions::forVoxelSize(0.05), &valid, &m);
    FeatureMatrix kept(std::count(valid.begin(), valid.end(), 1), 33);
    Eigen::Index k = 0;
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (valid[static_cast<std::size_t>(i)])
        kept.row(k++) = m.row(i);
    return kept;
  };
  const FeatureMatrix a = describe("3dmatch/fragments/7-scenes-redkitchen/cloud_bin_1.ply");
  const FeatureMatrix b0 = describe("3dmatch/fragments/7-scenes-redkitchen/cloud_bin_0.ply");
  REQUIRE(a.rows() > 4000);
  REQUIRE(b0.rows() > 4000);
  FeatureMatrix b(b0.rows() + 60, 33);
  b.topRows(b0.rows()) = b0;
  for (int d = 0; d < 30; ++d) {
    b.row(b0.rows() + d) = b0.row(97 * d);      // duplicate of an earlier row of B
    b.row(b0.rows() + 30 + d) = a.row(113 * d); // a row of A itself
  }
  std::vector<int> pruned(static_cast<std::size_t>(a.rows())), full_scan = pruned, portable = pruned,
                                                               portable_full = pruned;
  nearestDescriptorRows(a.data(), a.rows(), b.data(), b.rows(), 33, pruned.data(), true, true);
  nearestDescriptorRows(a.data(), a.rows(), b.data(), b.rows(), 33, full_scan.data(), true, false);
  nearestDescriptorRows(a.data(), a.rows(), b.data(), b.rows(), 33, portable.data(), false, true);
  nearestDescriptorRows(a.data(), a.rows(), b.data(), b.rows(), 33, portable_full.data(), false, false);
  CHECK(pruned == full_scan);
  CHECK(portable == portable_full);
  // The answer is the nearest row up to float rounding, and never a later duplicate.
  int checked = 0;
  for (Eigen::Index i = 0; i < a.rows(); i += 7, ++checked) {
    const int j = pruned[static_cast<std::size_t>(i)];
    REQUIRE(j >= 0);
    const double truth = (b.cast<double>().rowwise() - a.row(i).cast<double>()).rowwise().squaredNorm().minCoeff();
    CHECK((b.row(j).cast<double>() - a.row(i).cast<double>()).squaredNorm() <= truth + 1e-3 * (1.0 + truth));
    CHECK_FALSE((j >= b0.rows() && j < b0.rows() + 30)); // a copy loses to its earlier original
  }
  CHECK(checked > 500);
  for (int d = 0; d < 30; ++d) {
    const int j = pruned[static_cast<std::size_t>(113 * d)];
    CHECK((b.row(j) - a.row(113 * d)).squaredNorm() == 0.0f); // its own copy, or an earlier equal row
  }
  // Forty equal rows span every lane of a 16-column block: within a lane the earlier index must win
  // too, whichever block is visited first.
  FeatureMatrix copies(b0.rows() + 40, 33);
  copies.topRows(b0.rows()) = b0;
  for (int d = 0; d < 40; ++d)
    copies.row(b0.rows() + d) = b0.row(5);
  FeatureMatrix query = a.topRows(50);
  query.row(49) = b0.row(5);
  std::vector<int> got(50);
  nearestDescriptorRows(query.data(), 50, copies.data(), copies.rows(), 33, got.data());
  CHECK(got[49] == 5);
  // Non-finite rows (matchFeatures drops them first; the search itself must not trip over them):
  // a NaN row of A finds nothing, a NaN row of B is never the answer.
  FeatureMatrix with_nan = query, b_nan = b.topRows(300);
  with_nan(3, 7) = std::numeric_limits<float>::quiet_NaN();
  b_nan(10, 0) = std::numeric_limits<float>::infinity();
  b_nan(11, 5) = std::numeric_limits<float>::quiet_NaN();
  std::vector<int> nan_pruned(50), nan_full(50);
  nearestDescriptorRows(with_nan.data(), 50, b_nan.data(), 300, 33, nan_pruned.data(), true, true);
  nearestDescriptorRows(with_nan.data(), 50, b_nan.data(), 300, 33, nan_full.data(), true, false);
  CHECK(nan_pruned == nan_full);
  CHECK(nan_pruned[3] == -1);
  CHECK(std::count(nan_pruned.begin(), nan_pruned.end(), 10) + std::count(nan_pruned.begin(), nan_pruned.end(), 11) ==
        0);
  // Sizes around the block sizes (6 rows, 16 columns).
  for (const int nb : {1, 15, 16, 17, 33}) {
    std::vector<int> p(7), f(7);
    nearestDescriptorRows(a.data(), 7, b.data(), nb, 33, p.data(), true, true);
    nearestDescriptorRows(a.data(), 7, b.data(), nb, 33, f.data(), true, false);
    CHECK(p == f);
    CHECK(*std::min_element(p.begin(), p.end()) >= 0);
    CHECK(*std::max_element(p.begin(), p.end()) < nb);
  }
}

TEST_CASE("The pruned descriptor search does not stop short of a neighbour that lies along the axis", "[frontend]")
{
  // B spreads 1000 units along axis 0 and 100 along the others, so its principal axis is axis 0.
  // Each query has its nearest row 10 units along axis 0 (a projection gap equal to the distance,
  // the bound's limit) and a decoy 10.1 units along axis 1 (no gap): a bound any tighter than
  // |q_a - q_b| <= |a - b| stops at the decoy.
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> along(0.0f, 1000.0f), across(0.0f, 100.0f);
  const int background = 2000, queries = 100;
  FeatureMatrix b(background + 2 * queries, 33), a(queries, 33);
  auto draw = [&](FeatureMatrix& m, Eigen::Index i) {
    m(i, 0) = along(rng);
    for (int k = 1; k < 33; ++k)
      m(i, k) = across(rng);
  };
  for (int i = 0; i < background; ++i)
    draw(b, i);
  for (int q = 0; q < queries; ++q) {
    draw(a, q);
    b.row(background + 2 * q) = a.row(q);
    b(background + 2 * q, 1) += 10.1f; // decoy
    b.row(background + 2 * q + 1) = a.row(q);
    b(background + 2 * q + 1, 0) += 10.0f; // the nearest
  }
  for (const bool simd : {true, false}) {
    std::vector<int> got(queries);
    nearestDescriptorRows(a.data(), queries, b.data(), b.rows(), 33, got.data(), simd, true);
    int right = 0;
    for (int q = 0; q < queries; ++q)
      right += got[static_cast<std::size_t>(q)] == background + 2 * q + 1 ? 1 : 0;
    CHECK(right == queries);
  }
}
