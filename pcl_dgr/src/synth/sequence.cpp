// Scan sequences: one continuous hand-held loop trajectory per room, cut into fragments.
#include <pcl_dgr/omp_threads.h>
#include <pcl_dgr/synth/parallel.h>
#include "progress.h"

#include <pcl_dgr/synth/overlap.h>
#include <pcl_dgr/synth/random.h>
#include <pcl_dgr/synth/sequence.h>
#include <pcl_dgr/synth/trajectory.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pcl_dgr {
namespace synth {

namespace {

using detail::report;
using detail::secondsSince;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
/// Keys the sequence streams apart from the dataset streams of the same seed, so that a sequence
/// and a dataset of one seed share rooms but no camera path or sensor noise.
constexpr std::uint64_t kSequenceStream = 0x5E9C0E11ull;

double wrapAngle(double a) { return std::remainder(a, 2 * kPi); }

/// What is interpolated between waypoints (angles in radians, yaw unwrapped along the path).
struct CameraState {
  Eigen::Vector3d eye = Eigen::Vector3d::Zero();
  double yaw = 0, pitch = 0;
};

Eigen::Matrix4d poseOf(const Eigen::Vector3d& eye, double yaw, double pitch, double roll)
{
  const Eigen::Vector3d forward(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch));
  return lookAt(eye, eye + forward, roll);
}

/// An ellipse in the floor plan that the camera walks around.
struct LoopShape {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double semi_x = 1, semi_y = 1;

  Eigen::Vector2d point(double theta, double scale) const
  {
    return centre + scale * Eigen::Vector2d(semi_x * std::cos(theta), semi_y * std::sin(theta));
  }
  /// Yaw of the outward radius through `eye`: the reference of the gaze offsets.
  double radialYaw(const Eigen::Vector3d& eye) const { return std::atan2(eye.y() - centre.y(), eye.x() - centre.x()); }
  double perimeter() const // Ramanujan's approximation
  {
    const double a = semi_x, b = semi_y;
    return kPi * (3 * (a + b) - std::sqrt((3 * a + b) * (a + 3 * b)));
  }
};

/// Minimum of sum_i unary[i][s_i] + sum_i change[s_i][s_(i+1)] around a cycle of n steps with
/// ns states each (Viterbi from every start state). Returns the cost and the states.
std::pair<double, std::vector<int>> cyclicViterbi(int n, int ns, const std::vector<double>& unary,
                                                  const std::vector<double>& change)
{
  const double inf = std::numeric_limits<double>::infinity();
  auto run = [&](int start, std::vector<int>* back) {
    std::vector<double> cost(ns, inf), next(ns);
    cost[start] = unary[start];
    for (int i = 1; i < n; ++i) {
      for (int b = 0; b < ns; ++b) {
        double best = inf;
        int arg = 0;
        for (int a = 0; a < ns; ++a) {
          const double c = cost[a] + change[static_cast<std::size_t>(a) * ns + b];
          if (c < best) {
            best = c;
            arg = a;
          }
        }
        next[b] = best + unary[static_cast<std::size_t>(i) * ns + b];
        if (back)
          (*back)[static_cast<std::size_t>(i) * ns + b] = arg;
      }
      cost.swap(next);
    }
    double best = inf;
    int last = start;
    for (int a = 0; a < ns; ++a) {
      const double c = cost[a] + change[static_cast<std::size_t>(a) * ns + start];
      if (c < best) {
        best = c;
        last = a;
      }
    }
    return std::make_pair(best, last);
  };
  double best_total = inf;
  int best_start = 0;
  for (int s0 = 0; s0 < ns; ++s0) {
    const double total = run(s0, nullptr).first;
    if (total < best_total) {
      best_total = total;
      best_start = s0;
    }
  }
  // The back pointers of the best start only: run it once more.
  std::vector<int> back(static_cast<std::size_t>(n) * ns, 0), states(n);
  int s = run(best_start, &back).second;
  for (int i = n - 1; i >= 0; --i) {
    states[i] = s;
    if (i > 0)
      s = back[static_cast<std::size_t>(i) * ns + s];
  }
  return {best_total, states};
}

/// One candidate gaze of a waypoint: yaw relative to the outward radius, absolute pitch.
struct Gaze {
  double offset = 0, pitch = 0;
};

/// The plan of one loop of waypoints: where the camera is and where it looks.
struct LoopPlan {
  LoopShape shape;
  std::vector<double> thetas, scales; ///< position on the ellipse: shape.point(theta, scale)
  std::vector<Eigen::Vector3d> eyes;
  std::vector<Gaze> gazes;
  double cost = std::numeric_limits<double>::infinity(); ///< per waypoint; lower is better
};

/// Plans one loop of n waypoints (theta0 + direction * 2 pi i / n) on `shape`, both steps by
/// dynamic programming around the cycle:
///  1. eyes: the loop bends inward or outward (radial scale 0.4-1.7) and rises by up to 0.5 m
///     (above low furniture) where furniture blocks it, as little and as smoothly as it can;
///  2. gazes (18 yaws x 3 pitches): a view that passes the checks earns its object margin, one
///     that passes only the relaxed checks costs 3 and one that fails both 100; looking away
///     from the preferred direction (outward at the walls or inward across the room, whichever
///     plans better) costs 0.5 per rad^2 and changing the gaze between waypoints 12 per rad^2.
///     So the camera turns far from the loop's direction only to avoid views that fail, and
///     otherwise sweeps the room instead of staring at its best corner.
LoopPlan planLoop(const Scene& scene, const LoopShape& shape, double theta0, double direction, int n, double height,
                  double height_phase, double pitch0, const TrajectoryParams& p, const TrajectoryParams& relaxed)
{
  LoopPlan plan;
  plan.shape = shape;
  const double blocked = 1e6;

  std::vector<std::pair<double, double>> places; // (radial scale, raise)
  for (int k = 0; k < 14; ++k)
    for (double dz : {0.0, 0.25, 0.5})
      places.push_back({0.4 + 0.1 * k, dz});
  const int np = static_cast<int>(places.size());
  std::vector<double> place_cost(static_cast<std::size_t>(n) * np), place_change(static_cast<std::size_t>(np) * np);
  std::vector<double> heights(n);
  for (int i = 0; i < n; ++i) {
    const double theta = theta0 + direction * 2 * kPi * i / n;
    plan.thetas.push_back(theta);
    heights[i] = std::min(p.max_height, std::max(p.min_height, height + 0.12 * std::sin(2 * theta + height_phase)));
    for (int k = 0; k < np; ++k) {
      const Eigen::Vector2d xy = shape.point(theta, places[k].first);
      const Eigen::Vector3d eye(xy.x(), xy.y(), heights[i] + places[k].second);
      const double ds = places[k].first - 1.0;
      double c = 2.0 * ds * ds + 1.0 * places[k].second;
      if (!acceptableEye(scene, eye, p))
        c += acceptableEye(scene, eye, relaxed) ? 30.0 : blocked;
      place_cost[static_cast<std::size_t>(i) * np + k] = c;
    }
  }
  for (int a = 0; a < np; ++a)
    for (int b = 0; b < np; ++b) {
      const double ds = places[b].first - places[a].first, dz = places[b].second - places[a].second;
      place_change[static_cast<std::size_t>(a) * np + b] = 8.0 * ds * ds + 4.0 * dz * dz;
    }
  const auto eyes = cyclicViterbi(n, np, place_cost, place_change);
  if (eyes.first >= blocked)
    return plan;
  std::vector<char> strict_eye(n);
  for (int i = 0; i < n; ++i) {
    const int k = eyes.second[i];
    const Eigen::Vector2d xy = shape.point(plan.thetas[i], places[k].first);
    plan.scales.push_back(places[k].first);
    plan.eyes.push_back(Eigen::Vector3d(xy.x(), xy.y(), heights[i] + places[k].second));
    strict_eye[i] = place_cost[static_cast<std::size_t>(i) * np + k] < 30.0;
  }

  // Gazes: 18 yaws (20 degrees apart, from the outward radius) x 3 pitches, probed once.
  const double lo = p.min_pitch_deg * kDeg, hi = p.max_pitch_deg * kDeg;
  const std::array<double, 3> pitches = {{std::min(hi, std::max(lo, pitch0)),
                                          std::min(hi, std::max(lo, pitch0 - 12 * kDeg)),
                                          std::min(hi, std::max(lo, pitch0 + 10 * kDeg))}};
  constexpr int kYaws = 18;
  std::vector<double> quality(static_cast<std::size_t>(n) * kYaws * 3);
  for (int i = 0; i < n; ++i) {
    const double radial = shape.radialYaw(plan.eyes[i]);
    for (int y = 0; y < kYaws; ++y)
      for (int d = 0; d < 3; ++d) {
        const ViewScore v = probeView(scene, poseOf(plan.eyes[i], radial + y * 20 * kDeg, pitches[d], 0.0));
        double c = 100;
        if (strict_eye[i] && acceptableScore(v, p))
          c = -2.0 * std::min(0.3, v.object_fraction - p.min_view_objects);
        else if (acceptableScore(v, relaxed))
          c = 3;
        quality[(static_cast<std::size_t>(i) * kYaws + y) * 3 + d] = c;
      }
  }
  // Offsets from the preferred direction run over the full circle and are not wrapped: the cost
  // of a change counts the turn the camera makes, so the gaze cannot spin round.
  for (int half_turns : {0, 1}) { // preferred direction: outward, or inward across the room
    const double preferred = half_turns * kPi;
    std::vector<Gaze> cand;
    std::vector<int> yaw_index;
    for (int k = -kYaws / 2; k < kYaws / 2; ++k)
      for (int d = 0; d < 3; ++d) {
        Gaze g;
        g.offset = preferred + k * 20 * kDeg;
        g.pitch = pitches[d];
        cand.push_back(g);
        yaw_index.push_back(((k + half_turns * kYaws / 2) % kYaws + kYaws) % kYaws);
      }
    const int ns = static_cast<int>(cand.size());
    std::vector<double> view_cost(static_cast<std::size_t>(n) * ns);
    for (int i = 0; i < n; ++i)
      for (int s = 0; s < ns; ++s) {
        const double dy = cand[s].offset - preferred, dp = cand[s].pitch - pitch0;
        view_cost[static_cast<std::size_t>(i) * ns + s] =
            quality[(static_cast<std::size_t>(i) * kYaws + yaw_index[s]) * 3 + s % 3] + 0.5 * dy * dy + 2.0 * dp * dp;
      }
    std::vector<double> gaze_change(static_cast<std::size_t>(ns) * ns);
    for (int a = 0; a < ns; ++a)
      for (int b = 0; b < ns; ++b) {
        const double dy = cand[b].offset - cand[a].offset, dp = cand[b].pitch - cand[a].pitch;
        gaze_change[static_cast<std::size_t>(a) * ns + b] = 12.0 * dy * dy + 4.0 * dp * dp;
      }
    const auto gazes = cyclicViterbi(n, ns, view_cost, gaze_change);
    if (gazes.first / n >= plan.cost)
      continue;
    plan.cost = gazes.first / n;
    plan.gazes.clear();
    for (int i = 0; i < n; ++i)
      plan.gazes.push_back(cand[gazes.second[i]]);
  }
  return plan;
}

/// Catmull-Rom interpolation of four consecutive values at t in [0, 1] (between b and c).
template <typename T>
T catmullRom(const T& a, const T& b, const T& c, const T& d, double t)
{
  const double t2 = t * t, t3 = t2 * t;
  return 0.5 * ((2.0 * b) + (c - a) * t + (2.0 * a - 5.0 * b + 4.0 * c - d) * t2 + (3.0 * b - a - 3.0 * c + d) * t3);
}

CameraState interpolate(const std::vector<CameraState>& w, double u)
{
  const int n = static_cast<int>(w.size());
  const int i = std::min(n - 2, std::max(0, static_cast<int>(std::floor(u))));
  const double t = u - i;
  // Mirrored end points keep the curve straight at the ends instead of stopping there.
  auto at = [&](int k) -> CameraState {
    if (k < 0) {
      CameraState s;
      s.eye = 2 * w[0].eye - w[1].eye;
      s.yaw = 2 * w[0].yaw - w[1].yaw;
      s.pitch = 2 * w[0].pitch - w[1].pitch;
      return s;
    }
    if (k >= n) {
      CameraState s;
      s.eye = 2 * w[n - 1].eye - w[n - 2].eye;
      s.yaw = 2 * w[n - 1].yaw - w[n - 2].yaw;
      s.pitch = 2 * w[n - 1].pitch - w[n - 2].pitch;
      return s;
    }
    return w[k];
  };
  const CameraState a = at(i - 1), b = at(i), c = at(i + 1), d = at(i + 2);
  CameraState s;
  s.eye = catmullRom<Eigen::Vector3d>(a.eye, b.eye, c.eye, d.eye, t);
  s.yaw = catmullRom(a.yaw, b.yaw, c.yaw, d.yaw, t);
  s.pitch = catmullRom(a.pitch, b.pitch, c.pitch, d.pitch, t);
  return s;
}

/// Share of the views along one loop of the plan's smooth path (8 per segment, no hand motion)
/// that pass `check`: what decides between loops, since views between waypoints can fail where
/// the waypoints pass.
double passingShare(const Scene& scene, const LoopPlan& plan, const TrajectoryParams& check)
{
  const int n = static_cast<int>(plan.eyes.size()), per_segment = 8;
  std::vector<CameraState> w(n + 3);
  for (int i = 0; i < n + 3; ++i) {
    const int b = (i + n - 1) % n; // one waypoint before the loop, two after: the curve closes smoothly
    w[i].eye = plan.eyes[b];
    w[i].yaw = plan.shape.radialYaw(plan.eyes[b]) + plan.gazes[b].offset;
    w[i].pitch = plan.gazes[b].pitch;
    if (i > 0)
      w[i].yaw = w[i - 1].yaw + wrapAngle(w[i].yaw - w[i - 1].yaw);
  }
  int pass = 0;
  for (int i = 1; i <= n; ++i)
    for (int k = 0; k < per_segment; ++k) {
      const CameraState s = interpolate(w, i + static_cast<double>(k) / per_segment);
      pass += acceptableView(scene, poseOf(s.eye, s.yaw, s.pitch, 0.0), check);
    }
  return static_cast<double>(pass) / (n * per_segment);
}

/// Hand-held deviation from the smooth path at one frame; scaled as a whole by the envelope.
struct HandMotion {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double yaw = 0, pitch = 0, roll = 0;
};

/// Slowly varying hand motion: velocity and panning rate follow Ornstein-Uhlenbeck processes
/// like makeClip's, integrated with a leak that keeps the camera near the smooth path (a few cm,
/// a few degrees); roll drifts around zero; tremor is white per frame.
std::vector<HandMotion> handMotion(std::size_t frames, double dt, const TrajectoryParams& p, Rng& rng)
{
  const double tau = 0.7;      // correlation time of the hand motion (s), as makeClip
  const double leak_tau = 1.5; // how fast the hand returns to the path (s)
  const double roll_tau = 2.0; // correlation time of the roll (s)
  const double a = std::exp(-dt / tau), b = std::sqrt(1 - a * a);
  const double leak = std::min(1.0, dt / leak_tau);
  const double ar = std::exp(-dt / roll_tau), br = std::sqrt(1 - ar * ar);
  const double sigma_v = 0.4 * p.speed, sigma_w = 0.5 * p.yaw_rate_deg * kDeg, sigma_wp = 0.3 * p.yaw_rate_deg * kDeg;
  std::vector<HandMotion> out(frames);
  Eigen::Vector3d vel = Eigen::Vector3d::Zero(), offset = Eigen::Vector3d::Zero();
  double w_yaw = 0, w_pitch = 0, yaw = 0, pitch = 0, roll = rng.normal(0, p.roll_sigma_deg) * kDeg;
  for (std::size_t k = 0; k < frames; ++k) {
    if (k > 0) {
      vel = a * vel + b * sigma_v * Eigen::Vector3d(rng.normal(), rng.normal(), 0.3 * rng.normal());
      w_yaw = a * w_yaw + b * sigma_w * rng.normal();
      w_pitch = a * w_pitch + b * sigma_wp * rng.normal();
      offset += vel * dt - leak * offset;
      yaw += w_yaw * dt - leak * yaw;
      pitch += w_pitch * dt - leak * pitch;
      roll = ar * roll + br * p.roll_sigma_deg * kDeg * rng.normal();
    }
    const double tr = p.tremor_deg * kDeg;
    HandMotion& m = out[k];
    m.offset = offset + Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * p.tremor_m;
    m.yaw = yaw + tr * rng.normal();
    m.pitch = pitch + tr * rng.normal();
    m.roll = roll + tr * rng.normal();
  }
  return out;
}

Eigen::Matrix4d framePose(const CameraState& s, const HandMotion& m, double gain, const TrajectoryParams& p)
{
  // The pitch may leave its range by the hand motion a little, as in makeClip.
  const double pitch =
      std::min(p.max_pitch_deg * kDeg + 0.1, std::max(p.min_pitch_deg * kDeg - 0.1, s.pitch + gain * m.pitch));
  Eigen::Vector3d eye = s.eye + gain * m.offset;
  eye.z() = std::min(p.max_height, std::max(p.min_height, eye.z())); // the curve may overshoot a waypoint's height
  return poseOf(eye, s.yaw + gain * m.yaw, pitch, gain * m.roll);
}

} // namespace

std::string validate(const SequenceParams& p)
{
  std::ostringstream e;
  if (p.fragments < 2 || p.fragments > 100000)
    e << "fragments must be in [2, 100000]; ";
  if (p.frames_per_fragment < 1 || p.frames_per_fragment > 1000)
    e << "frames_per_fragment must be in [1, 1000]; ";
  if (!(p.loops > 0 && p.loops <= 20))
    e << "loops must be in (0, 20]; ";
  if (!(p.pair_min_overlap >= 0 && p.pair_min_overlap <= 1))
    e << "pair_min_overlap must be in [0, 1]; ";
  // The shared fields are checked by the dataset's rules; the pair-selection fields are unused.
  DatasetParams shared = p.base;
  const DatasetParams defaults;
  shared.num_scenes = 1;
  shared.fragments_per_scene = 0;
  shared.frames_per_fragment = p.frames_per_fragment;
  shared.num_pairs = defaults.num_pairs;
  shared.min_overlap = defaults.min_overlap;
  shared.max_overlap = defaults.max_overlap;
  shared.bin_width = defaults.bin_width;
  const std::string base = validate(shared);
  std::string s = e.str();
  if (!base.empty())
    s += base + "; ";
  if (s.size() >= 2)
    s.resize(s.size() - 2);
  return s;
}

std::vector<Eigen::Matrix4d> planSequence(const Scene& scene, const SequenceParams& params, std::uint64_t seed,
                                          SequenceViewStats* stats)
{
  const TrajectoryParams& p = params.base.trajectory;
  TrajectoryParams frame_check = p;
  frame_check.clearance = 0.8 * p.clearance;
  const TrajectoryParams relaxed = relaxedViewChecks(p);
  Rng rng(hashKey(seed, kSequenceStream, static_cast<std::uint64_t>(scene.index)));

  const std::size_t frames =
      static_cast<std::size_t>(params.fragments) * static_cast<std::size_t>(params.frames_per_fragment);
  const double dt = p.clip_duration / std::max(1, params.frames_per_fragment - 1);
  const double duration = dt * static_cast<double>(frames - 1);
  // Walking faster than twice the usual scanning speed would blur real frames; a bigger room
  // gets a loop that does not reach all of it rather than a hurried one.
  const double max_perimeter = std::max(1.0, 2.0 * p.speed * duration / params.loops);

  // 1. The loop: of up to 20 ellipses (5 centres x 4 sizes), each with its planned eyes and
  // gazes, the one whose smooth path passes the frame checks most often.
  const double height =
      rng.uniform(std::max(p.min_height, 1.2), std::max(std::max(p.min_height, 1.2), std::min(p.max_height, 1.7)));
  const double pitch0 = rng.uniform(std::max(p.min_pitch_deg, -28.0), std::min(p.max_pitch_deg, -8.0)) * kDeg;
  const double theta0 = rng.uniform(0, 2 * kPi);
  const double direction = rng.bernoulli(0.5) ? 1.0 : -1.0;
  const double height_phase = rng.uniform(0, 2 * kPi);
  const Eigen::Vector2d room_centre(0.5 * scene.room_size.x(), 0.5 * scene.room_size.y());
  const Eigen::Vector2d jitter(rng.uniform(-0.1, 0.1) * scene.room_size.x(),
                               rng.uniform(-0.1, 0.1) * scene.room_size.y());
  const double reach_x = std::max(0.3, 0.5 * scene.room_size.x() - p.clearance);
  const double reach_y = std::max(0.3, 0.5 * scene.room_size.y() - p.clearance);
  const int per_loop = 24; // waypoints per loop: 15 degrees apart
  LoopPlan plan;
  // Centres: the room's, and shifted by a fifth of the room along each axis (furniture is not
  // spread evenly, so the best loop is often off-centre).
  const std::array<Eigen::Vector2d, 5> shifts = {{{0, 0}, {0.2, 0}, {-0.2, 0}, {0, 0.2}, {0, -0.2}}};
  const std::array<double, 4> sizes = {{0.3, 0.5, 0.7, 0.85}};
  const int candidates = static_cast<int>(shifts.size() * sizes.size());
  std::vector<LoopPlan> plans(candidates);
  std::vector<double> shares(candidates, -1.0);
  double best_share = -1;
  // The centred loops first; the shifted ones only when those leave views to gain.
  for (const auto& range : {std::make_pair(0, static_cast<int>(sizes.size())),
                            std::make_pair(static_cast<int>(sizes.size()), candidates)}) {
    if (best_share >= 0.95)
      break;
#pragma omp parallel for schedule(dynamic, 1) if (!detail::inParallel())
    for (int c = range.first; c < range.second; ++c) {
      LoopShape shape;
      shape.centre = room_centre + jitter + shifts[c / sizes.size()].cwiseProduct(scene.room_size.head<2>());
      shape.semi_x = std::max(0.25, sizes[c % sizes.size()] * reach_x);
      shape.semi_y = std::max(0.25, sizes[c % sizes.size()] * reach_y);
      const double shrink = std::min(1.0, max_perimeter / shape.perimeter());
      shape.semi_x *= shrink;
      shape.semi_y *= shrink;
      plans[c] = planLoop(scene, shape, theta0, direction, per_loop, height, height_phase, pitch0, p, relaxed);
      if (std::isfinite(plans[c].cost))
        shares[c] = passingShare(scene, plans[c], frame_check);
    }
    for (int c = range.first; c < range.second; ++c) {
      if (!std::isfinite(plans[c].cost))
        continue;
      if (shares[c] > best_share + 1e-9 || (shares[c] > best_share - 1e-9 && plans[c].cost < plan.cost)) {
        best_share = shares[c];
        plan = plans[c];
      }
    }
  }
  if (!std::isfinite(plan.cost)) {
    std::ostringstream e;
    e << "synth: no free camera loop in scene " << scene.index << " (room " << scene.room_size.transpose()
      << "); the room may be too full";
    throw std::runtime_error(e.str());
  }

  // 2. Waypoints: the loop's plan, walked `loops` times. Each pass lands a little differently
  // (radius, height, gaze), as a person retracing a path would; a jittered waypoint that fails
  // the checks falls back to the planned one. Waypoint i repeats loop waypoint i % per_loop.
  const int segments = std::max(2, static_cast<int>(std::lround(params.loops * per_loop)));
  std::vector<CameraState> waypoints(static_cast<std::size_t>(segments) + 1);
  auto unwrapFrom = [&](std::size_t w) { // keeps the interpolation turning the short way
    for (std::size_t i = std::max<std::size_t>(w, 1); i < waypoints.size(); ++i)
      waypoints[i].yaw = waypoints[i - 1].yaw + wrapAngle(waypoints[i].yaw - waypoints[i - 1].yaw);
  };
  auto planWaypoint = [&](std::size_t i, double jitter_scale) {
    const std::size_t base = i % per_loop;
    const Gaze& gaze = plan.gazes[base];
    CameraState s;
    s.eye = plan.eyes[base];
    s.yaw = plan.shape.radialYaw(s.eye) + gaze.offset;
    s.pitch = gaze.pitch;
    const double scale = plan.scales[base] * (1.0 + std::max(-0.2, std::min(0.2, 0.08 * rng.normal())));
    const double h = s.eye.z() + 0.04 * rng.normal();
    const double yaw_jitter = rng.normal(0, 5 * kDeg), pitch_jitter = rng.normal(0, 3 * kDeg);
    if (jitter_scale > 0) {
      CameraState j;
      const Eigen::Vector2d xy =
          plan.shape.point(plan.thetas[base], plan.scales[base] + jitter_scale * (scale - plan.scales[base]));
      j.eye = Eigen::Vector3d(xy.x(), xy.y(), s.eye.z() + jitter_scale * (h - s.eye.z()));
      j.yaw = plan.shape.radialYaw(j.eye) + gaze.offset + jitter_scale * yaw_jitter;
      j.pitch = gaze.pitch + jitter_scale * pitch_jitter;
      if (acceptableView(scene, poseOf(j.eye, j.yaw, j.pitch, 0.0), p))
        s = j;
    }
    waypoints[i] = s;
    unwrapFrom(i);
  };
  for (std::size_t i = 0; i < waypoints.size(); ++i)
    planWaypoint(i, 1.0);

  // Frame times: each segment takes as long as its walk or its turn needs at the usual speeds,
  // smoothed over neighbours so that the pace changes gradually; then all are scaled to fill
  // the duration. Frame k sits at curve parameter u_of[k].
  std::vector<double> u_of(frames, 0.0);
  auto retime = [&]() {
    std::vector<double> effort(segments);
    for (int i = 0; i < segments; ++i) {
      const double walk = (waypoints[i + 1].eye - waypoints[i].eye).norm() / std::max(1e-3, p.speed);
      const double turn =
          (std::abs(waypoints[i + 1].yaw - waypoints[i].yaw) + std::abs(waypoints[i + 1].pitch - waypoints[i].pitch)) /
          std::max(1e-3, p.yaw_rate_deg * kDeg);
      effort[i] = std::max(walk, turn) + 0.2;
    }
    std::vector<double> smooth(segments);
    for (int i = 0; i < segments; ++i)
      smooth[i] = 0.5 * effort[i] + 0.25 * (effort[std::max(0, i - 1)] + effort[std::min(segments - 1, i + 1)]);
    std::vector<double> cumulative(segments + 1, 0.0);
    for (int i = 0; i < segments; ++i)
      cumulative[i + 1] = cumulative[i] + smooth[i];
    int seg = 0;
    for (std::size_t k = 0; k < frames; ++k) {
      const double e =
          frames > 1 ? cumulative[segments] * static_cast<double>(k) / static_cast<double>(frames - 1) : 0.0;
      while (seg < segments - 1 && cumulative[seg + 1] <= e)
        ++seg;
      u_of[k] = std::min(static_cast<double>(segments), seg + (e - cumulative[seg]) / smooth[seg]);
    }
  };
  retime();

  // 3. The smooth path must pass the frame checks everywhere. (a) The waypoint nearest to a
  // failing frame is planned again (another jitter, or none) while that lowers the failures of
  // the stretch it shapes. (b) Where a run of frames still fails even the relaxed checks (the
  // gaze sweeping past a bare wall or out of a window between two planned views), the gaze is
  // turned away from it by a smooth bump (raised cosine over the run and enough frames either
  // side to pan at most at 3 x yaw_rate): of turns up to 120 degrees and tilts of 10, the
  // smallest that leaves the fewest failing frames there.
  const int fade = std::max(2, static_cast<int>(std::lround(0.8 / dt)));
  const double max_pan = 3 * p.yaw_rate_deg * kDeg; // rad/s
  std::vector<double> turn_yaw(frames, 0.0), turn_pitch(frames, 0.0);
  auto pathAt = [&](std::size_t k) {
    CameraState s = interpolate(waypoints, u_of[k]);
    s.yaw += turn_yaw[k];
    s.pitch += turn_pitch[k];
    return s;
  };
  auto passes = [&](std::size_t k, const TrajectoryParams& check) {
    return acceptableView(scene, framePose(pathAt(k), HandMotion(), 0.0, p), check);
  };
  auto failuresNear = [&](std::size_t w) { // the frames whose curve segment depends on waypoint w
    int n = 0;
    for (std::size_t k = 0; k < frames; ++k)
      if (std::abs(u_of[k] - static_cast<double>(w)) < 2)
        n += !passes(k, frame_check);
    return n;
  };
  for (int round = 0; round < 3; ++round) {
    std::vector<std::size_t> replan;
    for (std::size_t k = 0; k < frames; ++k)
      if (!passes(k, frame_check)) {
        const std::size_t w = std::min(waypoints.size() - 1, static_cast<std::size_t>(std::lround(u_of[k])));
        if (replan.empty() || replan.back() != w)
          replan.push_back(w);
      }
    if (replan.empty())
      break;
    for (std::size_t w : replan) {
      int best_failures = failuresNear(w);
      for (double jitter_scale : {1.0, 0.5, 0.0}) {
        if (best_failures == 0)
          break;
        const std::vector<CameraState> keep = waypoints;
        const std::vector<double> keep_u = u_of;
        planWaypoint(w, jitter_scale);
        retime();
        const int failures = failuresNear(w);
        if (failures < best_failures) {
          best_failures = failures;
        } else {
          waypoints = keep;
          u_of = keep_u;
        }
      }
    }
  }
  for (int round = 0; round < 4; ++round) {
    std::vector<std::pair<std::size_t, std::size_t>> runs; // [first, last] frames failing the relaxed checks
    for (std::size_t k = 0; k < frames; ++k)
      if (!passes(k, relaxed)) {
        if (!runs.empty() && runs.back().second + static_cast<std::size_t>(fade) >= k)
          runs.back().second = k;
        else
          runs.push_back({k, k});
      }
    if (runs.empty())
      break;
    for (const auto& run : runs) {
      // A bump of `turn` degrees ramps over enough frames that the gaze pans at most at
      // max_pan; every candidate is judged on the frames of the widest bump.
      auto rampOf = [&](double turn) {
        return std::max(fade, static_cast<int>(std::ceil(0.5 * kPi * std::abs(turn) * kDeg / (max_pan * dt))));
      };
      auto lowEnd = [&](int ramp) {
        return run.first >= static_cast<std::size_t>(ramp) ? run.first - ramp : std::size_t(0);
      };
      auto highEnd = [&](int ramp) { return std::min(frames - 1, run.second + static_cast<std::size_t>(ramp)); };
      const std::array<double, 10> turns = {{20, -20, 40, -40, 60, -60, 90, -90, 120, -120}};
      const int widest = rampOf(turns.back());
      const std::size_t lo = lowEnd(widest), hi = highEnd(widest);
      auto failures = [&]() {
        int n = 0;
        for (std::size_t k = lo; k <= hi; ++k)
          n += !passes(k, relaxed);
        return n;
      };
      auto apply = [&](const std::vector<double>& yaw0, const std::vector<double>& pitch0_turn, double turn,
                       double tilt) {
        const int ramp = rampOf(turn);
        for (std::size_t k = lo; k <= hi; ++k) {
          double w = 0;
          if (k >= run.first && k <= run.second)
            w = 1;
          else {
            const double d = k < run.first ? static_cast<double>(run.first - k) : static_cast<double>(k - run.second);
            if (d <= ramp)
              w = 0.5 * (1 + std::cos(kPi * d / (ramp + 1)));
          }
          turn_yaw[k] = yaw0[k] + turn * kDeg * w;
          turn_pitch[k] = pitch0_turn[k] + tilt * kDeg * w;
        }
      };
      const std::vector<double> keep_yaw = turn_yaw, keep_pitch = turn_pitch;
      int best = failures();
      double best_turn = 0, best_tilt = 0;
      for (double turn : turns) {
        for (double tilt : {0.0, -10.0, 10.0}) {
          apply(keep_yaw, keep_pitch, turn, tilt);
          const int n = failures();
          if (n < best) {
            best = n;
            best_turn = turn;
            best_tilt = tilt;
          }
          if (best == 0)
            break;
        }
        if (best == 0)
          break;
      }
      apply(keep_yaw, keep_pitch, best_turn, best_tilt);
    }
  }
  std::vector<char> path_ok(frames);
  for (std::size_t k = 0; k < frames; ++k)
    path_ok[k] = passes(k, frame_check);

  // 4. Hand motion on top, faded out around frames where it would fail a check that the smooth
  // path passes (to zero at the frame, over `fade` frames on either side, so the motion stays
  // smooth). Every round silences the frames that failed, so this ends.
  const std::vector<HandMotion> hand = handMotion(frames, dt, p, rng);
  std::vector<double> gain(frames, 1.0);
  for (int round = 0; round < 64; ++round) {
    bool faded = false;
    for (std::size_t k = 0; k < frames; ++k) {
      if (gain[k] <= 0 ||
          acceptableView(scene, framePose(pathAt(k), hand[k], gain[k], p), path_ok[k] ? frame_check : relaxed))
        continue;
      const std::size_t lo = k >= static_cast<std::size_t>(fade) ? k - fade : 0;
      const std::size_t hi = std::min(frames - 1, k + static_cast<std::size_t>(fade));
      for (std::size_t j = lo; j <= hi; ++j)
        gain[j] = std::min(gain[j], std::abs(static_cast<double>(j) - static_cast<double>(k)) / fade);
      faded = true;
    }
    if (!faded)
      break;
  }
  std::vector<Eigen::Matrix4d> poses(frames);
  for (std::size_t k = 0; k < frames; ++k)
    poses[k] = framePose(pathAt(k), hand[k], gain[k], p);
  if (stats) {
    *stats = SequenceViewStats();
    stats->frames = frames;
    for (const Eigen::Matrix4d& pose : poses) {
      if (acceptableView(scene, pose, frame_check))
        ++stats->full;
      else if (acceptableView(scene, pose, relaxed))
        ++stats->relaxed;
      else
        ++stats->failing;
    }
  }
  return poses;
}

Sequence generateSequence(const SequenceParams& params, std::uint64_t seed, int scene_index,
                          const ProgressCallback& progress)
{
  const std::string problem = validate(params);
  if (!problem.empty())
    throw std::invalid_argument("synth: " + problem);
  if (scene_index < 0)
    throw std::invalid_argument("synth: scene_index must be >= 0");
  const ScopedOmpThreads guard(params.base.threads);
  Sequence seq;
  auto t0 = std::chrono::steady_clock::now();
  report(progress, "trajectory", 0, 1);
  seq.scene = SceneGenerator(params.base.scene, seed).makeScene(scene_index);
  const std::vector<Eigen::Matrix4d> poses = planSequence(seq.scene, params, seed, &seq.view_stats);
  if (seq.view_stats.failing > 0) {
    std::ostringstream w;
    w << "scene " << scene_index << ": " << seq.view_stats.failing << " of " << poses.size()
      << " frames fail even the relaxed view checks (a bare wall or a window where no turn of the gaze helps)";
    seq.warnings.push_back(w.str());
  }
  report(progress, "trajectory", 1, 1);
  seq.seconds_plan = secondsSince(t0);

  t0 = std::chrono::steady_clock::now();
  const int m = params.fragments, kf = params.frames_per_fragment;
  DatasetParams scan = params.base;
  scan.frames_per_fragment = kf;
  const std::uint64_t scan_seed = hashKey(seed, kSequenceStream);
  seq.fragments.resize(m);
  detail::runTasks(
      static_cast<std::size_t>(m),
      [&](std::size_t k) {
        const std::vector<Eigen::Matrix4d> clip(poses.begin() + static_cast<std::ptrdiff_t>(k) * kf,
                                                poses.begin() + static_cast<std::ptrdiff_t>(k + 1) * kf);
        seq.fragments[k] = scanFragment(seq.scene, static_cast<int>(k), clip, scan, scan_seed);
        seq.fragments[k].start_kind = "sequence";
      },
      progress, "fragments");
  seq.seconds_fragments = secondsSince(t0);

  // Overlap of every j > i onto i: estimated on a subset of j's points, then exact for the
  // consecutive pairs and for the pairs that may reach the threshold. Parallel over i, so that
  // one grid per thread is alive at a time.
  t0 = std::chrono::steady_clock::now();
  const double thr = params.base.overlap_threshold;
  std::vector<std::vector<double>> overlap(m);
  detail::runTasks(
      static_cast<std::size_t>(std::max(0, m - 1)),
      [&](std::size_t i) {
        const PointGrid grid(seq.fragments[i].points, thr);
        overlap[i].assign(m, 0.0);
        for (int j = static_cast<int>(i) + 1; j < m; ++j) {
          const Fragment& src = seq.fragments[j];
          if (src.points.empty() || grid.size() == 0)
            continue;
          const Eigen::Matrix4d T = relativeTransform(src, seq.fragments[i]);
          const std::size_t stride = std::max<std::size_t>(1, src.points.size() / 8000);
          double o = computeOverlap(src.points, grid, T, thr, stride);
          if (stride > 1 && (j == static_cast<int>(i) + 1 || o >= params.pair_min_overlap - 0.08))
            o = computeOverlap(src.points, grid, T, thr, 1);
          overlap[i][j] = o;
        }
      },
      progress, "overlaps");
  for (int i = 0; i < m - 1; ++i) {
    seq.consecutive_overlaps.push_back(overlap[i][i + 1]);
    for (int j = i + 1; j < m; ++j)
      if (overlap[i][j] >= params.pair_min_overlap) {
        FragmentPair pair;
        pair.target = i;
        pair.source = j;
        pair.transform = relativeTransform(seq.fragments[j], seq.fragments[i]);
        pair.overlap = overlap[i][j];
        seq.pairs.push_back(pair);
      }
  }
  seq.loop_closure_gap = std::max(2, static_cast<int>(std::ceil(0.5 * params.fragments / params.loops)));
  seq.seconds_pairs = secondsSince(t0);
  return seq;
}

Eigen::Matrix4d poseInFirstFragment(const Sequence& s, int k)
{
  if (k == 0)
    return Eigen::Matrix4d::Identity(); // exactly, not up to rounding
  return relativeTransform(s.fragments.at(static_cast<std::size_t>(k)), s.fragments.front());
}

int countLoopClosures(const Sequence& s)
{
  int n = 0;
  for (const FragmentPair& p : s.pairs)
    n += p.source - p.target >= s.loop_closure_gap;
  return n;
}

namespace {

void appendLogEntry(std::string& out, int a, int b, int n, const Eigen::Matrix4d& m)
{
  char buf[160];
  std::snprintf(buf, sizeof(buf), "%d\t %d\t %d\t\n", a, b, n);
  out += buf;
  for (int r = 0; r < 4; ++r) {
    // 17 significant digits: the matrix reads back bit for bit.
    std::snprintf(buf, sizeof(buf), " %.17g\t %.17g\t %.17g\t %.17g\t\n", m(r, 0), m(r, 1), m(r, 2), m(r, 3));
    out += buf;
  }
}

} // namespace

std::string gtLogText(const Sequence& s)
{
  std::string out;
  const int n = static_cast<int>(s.fragments.size());
  for (const FragmentPair& p : s.pairs)
    appendLogEntry(out, p.target, p.source, n, p.transform);
  return out;
}

std::string overlapLogText(const Sequence& s)
{
  std::string out;
  char buf[96];
  for (const FragmentPair& p : s.pairs) {
    std::snprintf(buf, sizeof(buf), "%d,%d,%.4f\n", p.target, p.source, p.overlap);
    out += buf;
  }
  return out;
}

std::string trajectoryLogText(const Sequence& s)
{
  std::string out;
  const int n = static_cast<int>(s.fragments.size());
  for (int k = 0; k < n; ++k)
    appendLogEntry(out, k, k, n, poseInFirstFragment(s, k));
  return out;
}

} // namespace synth
} // namespace pcl_dgr
