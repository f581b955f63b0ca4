// Scan sequences: determinism, one continuous trajectory, revisits, and the gt.log / trajectory.log
// conventions.
#include "synth_test_util.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <vector>

using namespace pcl_dgr::synth;

namespace {

/// Small enough for unit tests: 8 fragments of 6 frames at 80 x 60, a coarse fusion grid.
SequenceParams smallSequenceParams(int threads)
{
  SequenceParams p;
  p.fragments = 8;
  p.frames_per_fragment = 6;
  p.base.camera = CameraIntrinsics::kinect(80, 60);
  p.base.fusion.voxel_size = 0.02;
  p.base.threads = threads;
  return p;
}

const Sequence& smallSequence()
{
  static const Sequence s = generateSequence(smallSequenceParams(2), 31, 0);
  return s;
}

double rotationAngle(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b)
{
  const Eigen::Matrix3d r = a.topLeftCorner<3, 3>().transpose() * b.topLeftCorner<3, 3>();
  return std::acos(std::max(-1.0, std::min(1.0, 0.5 * (r.trace() - 1))));
}

double translation(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b)
{
  return (a.topRightCorner<3, 1>() - b.topRightCorner<3, 1>()).norm();
}

struct LogEntry {
  int a = 0, b = 0, n = 0;
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
};

std::vector<LogEntry> parseLog(const std::string& text)
{
  std::istringstream in(text);
  std::vector<LogEntry> out;
  LogEntry e;
  while (in >> e.a >> e.b >> e.n) {
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        in >> e.m(r, c);
    REQUIRE(in);
    out.push_back(e);
  }
  return out;
}

/// Share of (every 7th) point of `frag`, moved into the world by `to_world`, within 2.5 cm of a
/// true surface of the scene.
double onSurface(const Scene& scene, const Fragment& frag, const Eigen::Matrix4d& to_world)
{
  std::size_t n = 0, on = 0;
  for (std::size_t i = 0; i < frag.points.size(); i += 7) {
    on += scene.surfaceDistance((to_world * frag.points[i].cast<double>().homogeneous()).head<3>()) < 0.025;
    ++n;
  }
  return n ? static_cast<double>(on) / n : 0.0;
}

} // namespace

TEST_CASE("Sequences are bit-identical with 1 and 2 threads", "[synth][sequence]")
{
  const Sequence& a = smallSequence();
  const Sequence b = generateSequence(smallSequenceParams(1), 31, 0);
  REQUIRE(a.fragments.size() == 8);
  REQUIRE(b.fragments.size() == a.fragments.size());
  for (std::size_t k = 0; k < a.fragments.size(); ++k) {
    const Fragment& fa = a.fragments[k];
    const Fragment& fb = b.fragments[k];
    REQUIRE(fa.points.size() > 0);
    REQUIRE(fa.points.size() == fb.points.size());
    REQUIRE(std::memcmp(fa.points.data(), fb.points.data(), fa.points.size() * sizeof(Eigen::Vector3f)) == 0);
    REQUIRE(fa.frame_poses == fb.frame_poses);
  }
  REQUIRE(a.pairs.size() == b.pairs.size());
  for (std::size_t i = 0; i < a.pairs.size(); ++i) {
    REQUIRE(a.pairs[i].source == b.pairs[i].source);
    REQUIRE(a.pairs[i].target == b.pairs[i].target);
    REQUIRE(a.pairs[i].transform == b.pairs[i].transform);
    REQUIRE(a.pairs[i].overlap == b.pairs[i].overlap);
  }
  REQUIRE(a.consecutive_overlaps == b.consecutive_overlaps);
  REQUIRE(gtLogText(a) == gtLogText(b));
  // The room is scene 0 of the seed, as in generateDataset.
  const Scene same_room = SceneGenerator(smallSequenceParams(2).base.scene, 31).makeScene(0);
  CHECK(same_room.primitives.size() == a.scene.primitives.size());
  CHECK(same_room.room_size == a.scene.room_size);
}

TEST_CASE("A sequence is one continuous trajectory cut into consecutive fragments", "[synth][sequence]")
{
  const Sequence& s = smallSequence();
  const SequenceParams p = smallSequenceParams(2);
  std::vector<double> steps, turns;
  for (std::size_t k = 0; k < s.fragments.size(); ++k) {
    const Fragment& f = s.fragments[k];
    REQUIRE(f.index == static_cast<int>(k));
    REQUIRE(f.scene == 0);
    REQUIRE(f.frame_poses.size() == static_cast<std::size_t>(p.frames_per_fragment));
    REQUIRE(f.pose == f.frame_poses.front());
    for (std::size_t i = 1; i < f.frame_poses.size(); ++i) {
      steps.push_back(translation(f.frame_poses[i - 1], f.frame_poses[i]));
      turns.push_back(rotationAngle(f.frame_poses[i - 1], f.frame_poses[i]));
    }
  }
  std::vector<double> sorted_steps = steps, sorted_turns = turns;
  std::sort(sorted_steps.begin(), sorted_steps.end());
  std::sort(sorted_turns.begin(), sorted_turns.end());
  const double median_step = sorted_steps[sorted_steps.size() / 2], median_turn = sorted_turns[sorted_turns.size() / 2];
  REQUIRE(median_step > 0.005); // the camera walks
  // Across every fragment boundary the camera moves by one frame step, like within fragments
  // (not by a jump to a new start), and never faster than the fastest step inside fragments.
  const double max_step = sorted_steps.back(), max_turn = sorted_turns.back();
  for (std::size_t k = 0; k + 1 < s.fragments.size(); ++k) {
    const Eigen::Matrix4d& last = s.fragments[k].frame_poses.back();
    const Eigen::Matrix4d& next = s.fragments[k + 1].frame_poses.front();
    INFO("boundary " << k << ": step " << translation(last, next) << " m, turn " << rotationAngle(last, next)
                     << " rad; median step " << median_step << " m, turn " << median_turn << " rad");
    CHECK(translation(last, next) > 0);
    CHECK(translation(last, next) < std::max(3 * median_step, 1.2 * max_step));
    CHECK(rotationAngle(last, next) < std::max(3 * median_turn, 1.2 * max_turn));
  }
  // Every frame is checked: the counts add up, and the camera stays clear of furniture.
  const SequenceViewStats& v = s.view_stats;
  REQUIRE(v.frames == s.fragments.size() * static_cast<std::size_t>(p.frames_per_fragment));
  REQUIRE(v.full + v.relaxed + v.failing == v.frames);
  CHECK(v.full > 0);
  for (const Fragment& f : s.fragments)
    for (const Eigen::Matrix4d& pose : f.frame_poses) {
      const Eigen::Vector3d eye = pose.topRightCorner<3, 1>();
      CHECK(s.scene.isFree(eye, 0.3));
      CHECK(eye.z() >= p.base.trajectory.min_height - 1e-9);
      CHECK(eye.z() <= p.base.trajectory.max_height + 1e-9);
    }
}

TEST_CASE("Late fragments of a sequence revisit early ones", "[synth][sequence]")
{
  const Sequence& s = smallSequence();
  REQUIRE(s.consecutive_overlaps.size() == s.fragments.size() - 1);
  int non_consecutive = 0;
  for (const FragmentPair& pr : s.pairs) {
    REQUIRE(pr.target < pr.source);
    REQUIRE(pr.overlap >= 0.3);
    non_consecutive += pr.source - pr.target >= 2;
  }
  INFO("pairs " << s.pairs.size() << ", loop closure gap " << s.loop_closure_gap);
  CHECK(non_consecutive >= 1);
  // 8 fragments walked 1.5 times: a loop takes 5.3 fragments, so a pair 3 or more apart overlaps
  // only because the camera came back.
  CHECK(s.loop_closure_gap == 3);
  CHECK(countLoopClosures(s) >= 1);
}

TEST_CASE("gt.log entries map fragment j into fragment i, as 3DMatch's", "[synth][sequence]")
{
  const Sequence& s = smallSequence();
  const std::vector<LogEntry> entries = parseLog(gtLogText(s));
  REQUIRE(entries.size() == s.pairs.size());
  REQUIRE(!entries.empty());
  const int m = static_cast<int>(s.fragments.size());
  for (const LogEntry& e : entries) {
    REQUIRE(e.n == m);
    REQUIRE(e.a < e.b);
    const Fragment& fi = s.fragments[e.a];
    const Fragment& fj = s.fragments[e.b];
    // p_i = T_ij p_j with T_ij = inv(P_i) P_j, written so that it reads back to the last bit.
    REQUIRE(e.m == relativeTransform(fj, fi));
    REQUIRE(e.m.isApprox(fi.pose.inverse() * fj.pose, 1e-12));
    // The points of j, moved by T_ij into frame i and from there into the world by P_i, lie on
    // the true surfaces; the inverse convention puts them elsewhere.
    const double right = onSurface(s.scene, fj, fi.pose * e.m);
    const double wrong = onSurface(s.scene, fj, fi.pose * e.m.inverse());
    INFO("entry " << e.a << " " << e.b << ": " << right << " on the surfaces, " << wrong << " with the inverse");
    CHECK(right > 0.9);
    CHECK(wrong < right - 0.2);
    // The overlap (share of j's points near i after T_ij) reaches the threshold.
    CHECK(computeOverlap(fj.points, fi.points, e.m, smallSequenceParams(2).base.overlap_threshold) >= 0.3 - 1e-12);
  }
  // gt_overlap.log lists the same pairs in the same order.
  std::istringstream ov(overlapLogText(s));
  std::string line;
  std::size_t n = 0;
  while (std::getline(ov, line)) {
    int i = -1, j = -1;
    double o = 0;
    REQUIRE(std::sscanf(line.c_str(), "%d,%d,%lf", &i, &j, &o) == 3);
    REQUIRE(n < s.pairs.size());
    CHECK(i == s.pairs[n].target);
    CHECK(j == s.pairs[n].source);
    CHECK(o == Approx(s.pairs[n].overlap).margin(1e-4));
    ++n;
  }
  CHECK(n == s.pairs.size());
}

TEST_CASE("trajectory.log holds the poses relative to the first fragment", "[synth][sequence]")
{
  const Sequence& s = smallSequence();
  const std::vector<LogEntry> entries = parseLog(trajectoryLogText(s));
  REQUIRE(entries.size() == s.fragments.size());
  REQUIRE(entries.front().m == Eigen::Matrix4d::Identity());
  for (std::size_t k = 0; k < entries.size(); ++k) {
    REQUIRE(entries[k].a == static_cast<int>(k));
    REQUIRE(entries[k].b == static_cast<int>(k));
    REQUIRE(entries[k].n == static_cast<int>(s.fragments.size()));
    // p_0 = P_k p_k: P_0 * P_k maps fragment k into the world like its own pose.
    CHECK((s.fragments.front().pose * entries[k].m).isApprox(s.fragments[k].pose, 1e-9));
  }
}

TEST_CASE("Sequence parameters are validated", "[synth][sequence]")
{
  SequenceParams p;
  CHECK(validate(p).empty());
  p.fragments = 1;
  CHECK(!validate(p).empty());
  p = SequenceParams();
  p.loops = 0;
  CHECK(!validate(p).empty());
  p = SequenceParams();
  p.pair_min_overlap = 1.5;
  CHECK(!validate(p).empty());
  p = SequenceParams();
  p.base.fusion.voxel_size = 0;
  CHECK(!validate(p).empty());
  // The pair-selection fields of the base do not matter here.
  p = SequenceParams();
  p.base.min_overlap = 0.9;
  p.base.max_overlap = 0.1;
  CHECK(validate(p).empty());
  CHECK_THROWS_AS(generateSequence(p, 1, -1), std::invalid_argument);
}
