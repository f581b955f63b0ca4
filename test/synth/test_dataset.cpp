// The dataset pipeline: determinism, ground truth, overlap control.
#include "synth_test_util.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>

using namespace pcl_dgr::synth;

namespace {

const Dataset& smallDataset()
{
  static const Dataset d = [] {
    DatasetParams p = synth_test::smallParams();
    p.threads = 2;
    return generateDataset(p, 1234);
  }();
  return d;
}

/// Overlap recomputed independently: double precision, std::unordered_map grid, no early exit.
double referenceOverlap(const std::vector<Eigen::Vector3f>& src, const std::vector<Eigen::Vector3f>& tgt,
                        const Eigen::Matrix4d& T, double thr)
{
  auto key = [thr](const Eigen::Vector3d& p) {
    const long long x = static_cast<long long>(std::floor(p.x() / thr)),
                    y = static_cast<long long>(std::floor(p.y() / thr)),
                    z = static_cast<long long>(std::floor(p.z() / thr));
    return (x * 73856093LL) ^ (y * 19349663LL) ^ (z * 83492791LL);
  };
  std::unordered_map<long long, std::vector<Eigen::Vector3d>> cells;
  for (const Eigen::Vector3f& p : tgt)
    cells[key(p.cast<double>())].push_back(p.cast<double>());
  std::size_t hits = 0;
  for (const Eigen::Vector3f& p : src) {
    const Eigen::Vector3d q = (T * p.cast<double>().homogeneous()).head<3>();
    bool found = false;
    for (int dx = -1; dx <= 1 && !found; ++dx)
      for (int dy = -1; dy <= 1 && !found; ++dy)
        for (int dz = -1; dz <= 1 && !found; ++dz) {
          auto it = cells.find(key(q + Eigen::Vector3d(dx, dy, dz) * thr));
          if (it == cells.end())
            continue;
          for (const Eigen::Vector3d& t : it->second)
            if ((t - q).norm() <= thr) {
              found = true;
              break;
            }
        }
    hits += found;
  }
  return static_cast<double>(hits) / src.size();
}

struct Residuals {
  double overlap_share; ///< share of the reference points within `close` of the target
  double median;        ///< median nearest-neighbour distance of the reference points
};

/// Residuals of the source points that overlap under the true T (nearest target point within
/// 5 cm), measured under `T`.
Residuals residuals(const Fragment& src, const Fragment& tgt, const Eigen::Matrix4d& T_true, const Eigen::Matrix4d& T,
                    double close)
{
  const PointGrid grid(tgt.points, 0.05);
  std::vector<double> d;
  std::size_t within = 0, n = 0;
  for (std::size_t i = 0; i < src.points.size(); i += 3) {
    const Eigen::Vector3f p = src.points[i];
    const Eigen::Vector3f q_true = (T_true.cast<float>() * p.homogeneous()).head<3>();
    if (!std::isfinite(grid.nearestDistance(q_true, 0.05f)))
      continue; // outside the overlap
    const Eigen::Vector3f q = (T.cast<float>() * p.homogeneous()).head<3>();
    const float nd = grid.nearestDistance(q, 0.05f);
    d.push_back(std::isfinite(nd) ? nd : 0.05);
    within += nd <= close;
    ++n;
  }
  std::sort(d.begin(), d.end());
  return {n ? static_cast<double>(within) / n : 0.0, d.empty() ? 1.0 : d[d.size() / 2]};
}

Eigen::Matrix4d perturbed(const Eigen::Matrix4d& T, const Eigen::Vector3d& shift, double angle_deg,
                          const Eigen::Vector3d& axis, const Eigen::Vector3d& pivot)
{
  Eigen::Affine3d a = Eigen::Affine3d::Identity();
  a.translate(pivot + shift);
  a.rotate(Eigen::AngleAxisd(angle_deg * M_PI / 180.0, axis.normalized()));
  a.translate(-pivot);
  return a.matrix() * T;
}

} // namespace

TEST_CASE("Datasets are bit-identical with 1 and 2 threads", "[synth][dataset]")
{
  DatasetParams p = synth_test::smallParams();
  p.num_scenes = 1;
  p.fragments_per_scene = 4;
  p.num_pairs = 4;
  p.threads = 1;
  const Dataset a = generateDataset(p, 99);
  p.threads = 2;
  const Dataset b = generateDataset(p, 99);
  REQUIRE(a.fragments.size() == b.fragments.size());
  for (std::size_t i = 0; i < a.fragments.size(); ++i) {
    REQUIRE(a.fragments[i].points.size() == b.fragments[i].points.size());
    REQUIRE(a.fragments[i].points.size() > 0);
    REQUIRE(std::memcmp(a.fragments[i].points.data(), b.fragments[i].points.data(),
                        a.fragments[i].points.size() * sizeof(Eigen::Vector3f)) == 0);
    REQUIRE(a.fragments[i].pose == b.fragments[i].pose);
  }
  REQUIRE(a.pairs.size() == b.pairs.size());
  for (std::size_t i = 0; i < a.pairs.size(); ++i) {
    REQUIRE(a.pairs[i].source == b.pairs[i].source);
    REQUIRE(a.pairs[i].target == b.pairs[i].target);
    REQUIRE(a.pairs[i].transform == b.pairs[i].transform);
    REQUIRE(a.pairs[i].overlap == b.pairs[i].overlap);
  }
  // A different seed gives different data.
  const Dataset c = generateDataset(p, 100);
  CHECK(c.fragments[0].pose != a.fragments[0].pose);
}

TEST_CASE("Ground truth of every pair checks out, and wrong transforms fail the same check", "[synth][dataset]")
{
  const Dataset& d = smallDataset();
  REQUIRE(d.pairs.size() >= 6);
  const double close = 0.015; // about two voxels of the test grid: a few sigma of the fused noise
  for (const FragmentPair& pr : d.pairs) {
    const Fragment& s = d.fragments[pr.source];
    const Fragment& t = d.fragments[pr.target];
    REQUIRE(s.scene == t.scene);
    // T = inv(P_tgt) P_src, rigid.
    REQUIRE(pr.transform.isApprox(t.pose.inverse() * s.pose, 1e-12));
    const Eigen::Matrix3d R = pr.transform.topLeftCorner<3, 3>();
    REQUIRE((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-9);
    REQUIRE(R.determinant() == Approx(1.0).margin(1e-9));
    REQUIRE(pr.transform.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)));

    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3f& p : s.points)
      centroid += p.cast<double>();
    centroid /= s.points.size();
    const Eigen::Vector3d pivot = (pr.transform * centroid.homogeneous()).head<3>();
    // (1) The fragments agree with each other under T: overlapping source points lie within a few
    // noise sigmas of the target fragment.
    const Residuals good = residuals(s, t, pr.transform, pr.transform, close);
    // (2) T agrees with the true scene: source points moved by T into the target frame, then by
    // the target pose into the world, lie on the true surfaces.
    const Scene& scene = d.scenes[s.scene];
    auto offSurface = [&](const Eigen::Matrix4d& T) {
      // Share of source points more than 2.5 cm from every true surface (about 4 sigma of the
      // fused noise at this test's 12 mm grid).
      const Eigen::Matrix4d to_world = t.pose * T;
      std::size_t n = 0, off = 0;
      for (std::size_t i = 0; i < s.points.size(); i += std::max<std::size_t>(1, s.points.size() / 700)) {
        off += scene.surfaceDistance((to_world * s.points[i].cast<double>().homogeneous()).head<3>()) > 0.025;
        ++n;
      }
      return static_cast<double>(off) / n;
    };
    const double off = offSurface(pr.transform);
    INFO("pair " << pr.source << "->" << pr.target << " overlap " << pr.overlap << ": true T: " << good.overlap_share
                 << " of the overlapping points within " << close << " m of the target (median " << good.median
                 << " m), " << off << " off the true surfaces");
    CHECK(good.overlap_share > 0.8);
    CHECK(good.median < 0.008);
    CHECK(off < 0.03);
    // Wrong by 5 cm along each axis, or by 3 degrees about each axis (through the source centroid).
    double mean_bad_share = 0;
    for (int k = 0; k < 9; ++k) {
      Eigen::Vector3d shift = Eigen::Vector3d::Zero(), axis = Eigen::Vector3d::UnitX();
      double angle = 0;
      if (k < 6)
        shift[k / 2] = (k % 2 ? -0.05 : 0.05);
      else {
        axis = Eigen::Vector3d::Unit(k - 6);
        angle = 3.0;
      }
      const Eigen::Matrix4d wrong = perturbed(pr.transform, shift, angle, axis, pivot);
      const double bad_off = offSurface(wrong);
      mean_bad_share += residuals(s, t, pr.transform, wrong, close).overlap_share / 9;
      INFO("perturbation " << k << ": " << bad_off << " off the true surfaces");
      // Points on planes parallel to the error stay close, so only the others move off.
      CHECK(bad_off > off + 0.02);
    }
    // A plane seen by both fragments hides a shift along it, so the fragment-to-fragment test is
    // applied on average over the nine wrong transforms.
    CHECK(mean_bad_share < good.overlap_share - 0.2);
  }
}

TEST_CASE("Fragments are in their own camera frame and on the true scene surfaces", "[synth][dataset]")
{
  const Dataset& d = smallDataset();
  REQUIRE(d.fragments.size() == 12);
  for (const Fragment& f : d.fragments) {
    REQUIRE(f.frame_poses.size() == 6);
    REQUIRE(f.pose == f.frame_poses[0]);
    // In the camera frame, points are in front of the camera (z forward), within the sensor's range
    // plus the motion of the clip.
    std::size_t in_front = 0, on_surface = 0, n = 0;
    for (std::size_t i = 0; i < f.points.size(); i += 11) {
      in_front += f.points[i].z() > 0.3f;
      const Eigen::Vector3d w = (f.pose * f.points[i].cast<double>().homogeneous()).head<3>();
      on_surface += d.scenes[f.scene].surfaceDistance(w) < 0.02;
      ++n;
    }
    CHECK(in_front > 0.97 * n);
    CHECK(on_surface > 0.9 * n);
  }
}

TEST_CASE("Reported overlaps agree with an independent recomputation and honour the range", "[synth][dataset]")
{
  const Dataset& d = smallDataset();
  const DatasetParams p = synth_test::smallParams();
  std::vector<int> per_bin(d.bin_edges.size() - 1, 0);
  REQUIRE(d.bin_edges.size() == 4);
  for (const FragmentPair& pr : d.pairs) {
    const double ref = referenceOverlap(d.fragments[pr.source].points, d.fragments[pr.target].points, pr.transform,
                                        p.overlap_threshold);
    CHECK(pr.overlap == Approx(ref).margin(0.002));
    CHECK(pr.overlap >= p.min_overlap);
    CHECK(pr.overlap <= p.max_overlap);
    const int b = std::min(2, static_cast<int>((pr.overlap - p.min_overlap) / 0.2));
    ++per_bin[b];
  }
  CHECK(per_bin == d.pairs_per_bin);
  // Even spread: every bin with enough candidates gets its share (9 pairs, 3 bins).
  for (std::size_t b = 0; b < per_bin.size(); ++b)
    if (d.candidates_per_bin[b] >= 6)
      CHECK(per_bin[b] >= 2);
  CHECK(static_cast<int>(d.pairs.size()) == p.num_pairs);
  // No unordered pair twice.
  for (std::size_t i = 0; i < d.pairs.size(); ++i)
    for (std::size_t j = i + 1; j < d.pairs.size(); ++j) {
      const bool same =
          std::min(d.pairs[i].source, d.pairs[i].target) == std::min(d.pairs[j].source, d.pairs[j].target) &&
          std::max(d.pairs[i].source, d.pairs[i].target) == std::max(d.pairs[j].source, d.pairs[j].target);
      CHECK_FALSE(same);
    }
}

TEST_CASE("Pair selection spreads a larger request evenly over 10 % bins", "[synth][dataset]")
{
  // Reuse the fragments of the small dataset with another overlap range.
  const Dataset& d = smallDataset();
  DatasetParams p = synth_test::smallParams();
  p.min_overlap = 0.1;
  p.max_overlap = 0.9;
  p.bin_width = 0.1;
  p.num_pairs = 16;
  Dataset stats;
  const std::vector<FragmentPair> pairs = makePairs(d.fragments, p, 5, &stats);
  REQUIRE(stats.pairs_per_bin.size() == 8);
  int total = 0;
  for (std::size_t b = 0; b < 8; ++b) {
    total += stats.pairs_per_bin[b];
    if (stats.candidates_per_bin[b] >= 8)
      CHECK(stats.pairs_per_bin[b] >= 2);
  }
  CHECK(total == static_cast<int>(pairs.size()));
  for (const FragmentPair& pr : pairs) {
    CHECK(pr.overlap >= 0.1);
    CHECK(pr.overlap <= 0.9);
  }
  // Asking for more than the candidates allow returns what exists, with a warning.
  p.num_pairs = 100000;
  Dataset stats2;
  const std::vector<FragmentPair> all = makePairs(d.fragments, p, 5, &stats2);
  CHECK(all.size() < 100000);
  CHECK_FALSE(stats2.warnings.empty());
}

TEST_CASE("Invalid parameters are rejected with a message", "[synth][dataset]")
{
  DatasetParams p;
  CHECK(validate(p).empty());
  p.min_overlap = 0.9;
  p.max_overlap = 0.1;
  CHECK_FALSE(validate(p).empty());
  CHECK_THROWS_AS(generateDataset(p, 0), std::invalid_argument);
  p = DatasetParams();
  p.fusion.voxel_size = 0;
  CHECK_FALSE(validate(p).empty());
  p = DatasetParams();
  p.frames_per_fragment = 0;
  CHECK_FALSE(validate(p).empty());
}
