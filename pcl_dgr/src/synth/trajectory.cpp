// Hand-held camera paths.
#include <pcl_dgr/synth/trajectory.h>

#include <algorithm>
#include <cmath>

namespace pcl_dgr {
namespace synth {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

Eigen::Vector3d forwardOf(double yaw, double pitch)
{
  return Eigen::Vector3d(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch));
}

Eigen::Matrix4d poseFrom(const Eigen::Vector3d& eye, double yaw, double pitch, double roll)
{
  return lookAt(eye, eye + forwardOf(yaw, pitch), roll);
}

} // namespace

Eigen::Matrix4d lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double roll)
{
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d up(0, 0, 1);
  if (std::abs(z.dot(up)) > 0.999)
    up = Eigen::Vector3d(0, 1, 0);
  const Eigen::Vector3d x = z.cross(up).normalized(); // camera right
  const Eigen::Vector3d y = z.cross(x);               // camera down
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  r = r * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
  pose.topLeftCorner<3, 3>() = r;
  pose.topRightCorner<3, 1>() = eye;
  return pose;
}

ViewScore probeView(const Scene& scene, const Eigen::Matrix4d& pose)
{
  const int nu = 16, nv = 12;
  const Eigen::Matrix3f R = pose.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f o = pose.topRightCorner<3, 1>().cast<float>();
  std::vector<float> depths;
  depths.reserve(nu * nv);
  int valid = 0, objects = 0;
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      // Kinect field of view: 640x480 pixels at f = 585.
      const float x = static_cast<float>(((i + 0.5) / nu - 0.5) * 640.0 / 585.0);
      const float y = static_cast<float>(((j + 0.5) / nv - 0.5) * 480.0 / 585.0);
      RayHit hit;
      if (scene.intersect(o, R * Eigen::Vector3f(x, y, 1.0f), 1e-3f, 50.0f, hit)) {
        depths.push_back(hit.t);
        const bool in_range = hit.t >= 0.5f && hit.t <= 3.5f;
        valid += in_range;
        objects += in_range && scene.primitives[hit.primitive].object_id >= 0;
      } else {
        depths.push_back(1e3f);
      }
    }
  ViewScore score;
  score.valid_fraction = static_cast<double>(valid) / (nu * nv);
  score.object_fraction = static_cast<double>(objects) / (nu * nv);
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  score.median_depth = depths[depths.size() / 2];
  return score;
}

bool acceptableEye(const Scene& scene, const Eigen::Vector3d& eye, const TrajectoryParams& p)
{
  if (eye.z() < p.min_height - 1e-9 || eye.z() > p.max_height + 1e-9)
    return false;
  return scene.isFree(eye, p.clearance);
}

bool acceptableScore(const ViewScore& s, const TrajectoryParams& p)
{
  return s.valid_fraction >= p.min_view_valid && s.object_fraction >= p.min_view_objects &&
         s.median_depth >= p.min_view_depth && s.median_depth <= p.max_view_depth;
}

bool acceptableView(const Scene& scene, const Eigen::Matrix4d& pose, const TrajectoryParams& p)
{
  // The position test is cheap; the probe casts 192 rays.
  return acceptableEye(scene, pose.topRightCorner<3, 1>(), p) && acceptableScore(probeView(scene, pose), p);
}

TrajectoryParams relaxedViewChecks(const TrajectoryParams& p)
{
  TrajectoryParams relaxed = p;
  relaxed.clearance = std::min(relaxed.clearance, 0.3);
  relaxed.min_view_valid = std::min(relaxed.min_view_valid, 0.4);
  relaxed.min_view_objects = std::min(relaxed.min_view_objects, 0.1);
  relaxed.min_view_depth = std::min(relaxed.min_view_depth, 0.7);
  relaxed.max_view_depth = std::max(relaxed.max_view_depth, 3.4);
  return relaxed;
}

bool sampleViewpoint(const Scene& scene, const TrajectoryParams& p, Rng& rng, Eigen::Matrix4d& pose, int max_tries)
{
  const Eigen::Vector3d size = scene.room_size;
  const double hmax = std::min(p.max_height, size.z() - p.clearance);
  for (int k = 0; k < max_tries; ++k) {
    const Eigen::Vector3d eye(rng.uniform(p.clearance, size.x() - p.clearance),
                              rng.uniform(p.clearance, size.y() - p.clearance),
                              rng.uniform(p.min_height, std::max(p.min_height, hmax)));
    const double yaw = rng.uniform(0, 2 * 3.14159265358979323846);
    const double pitch = rng.uniform(p.min_pitch_deg, p.max_pitch_deg) * kDeg;
    const double roll = rng.normal(0, p.roll_sigma_deg) * kDeg;
    const Eigen::Matrix4d cand = poseFrom(eye, yaw, pitch, roll);
    if (acceptableView(scene, cand, p)) {
      pose = cand;
      return true;
    }
  }
  return false;
}

bool perturbViewpoint(const Scene& scene, const Eigen::Matrix4d& base, double magnitude, double max_shift,
                      double max_turn_deg, const TrajectoryParams& p, Rng& rng, Eigen::Matrix4d& pose, int max_tries)
{
  const Eigen::Vector3d eye0 = base.topRightCorner<3, 1>();
  const Eigen::Vector3d f = base.col(2).head<3>();
  const double yaw0 = std::atan2(f.y(), f.x()), pitch0 = std::asin(std::max(-1.0, std::min(1.0, f.z())));
  for (int k = 0; k < max_tries; ++k) {
    const double a = rng.uniform(0, 2 * 3.14159265358979323846);
    const double shift = magnitude * max_shift * std::sqrt(rng.uniform());
    const Eigen::Vector3d eye =
        eye0 + Eigen::Vector3d(shift * std::cos(a), shift * std::sin(a), rng.normal(0, 0.1 * magnitude));
    const double yaw = yaw0 + magnitude * max_turn_deg * kDeg * rng.uniform(-1, 1);
    const double pitch = std::min(
        p.max_pitch_deg * kDeg, std::max(p.min_pitch_deg * kDeg, pitch0 + magnitude * 12 * kDeg * rng.uniform(-1, 1)));
    const Eigen::Matrix4d cand = poseFrom(eye, yaw, pitch, rng.normal(0, p.roll_sigma_deg) * kDeg);
    if (acceptableView(scene, cand, p)) {
      pose = cand;
      return true;
    }
  }
  return false;
}

std::vector<Eigen::Matrix4d> makeClip(const Scene& scene, const Eigen::Matrix4d& start, int frames,
                                      const TrajectoryParams& p, Rng& rng)
{
  std::vector<Eigen::Matrix4d> poses;
  if (frames <= 0)
    return poses;
  poses.reserve(frames);
  poses.push_back(start);
  const double dt = frames > 1 ? p.clip_duration / (frames - 1) : 0.0;
  const double tau = 0.7; // correlation time of the hand motion (s)
  const double a = std::exp(-dt / tau);
  const double b = std::sqrt(1 - a * a);
  Eigen::Vector3d eye = start.topRightCorner<3, 1>();
  const Eigen::Vector3d f = start.col(2).head<3>();
  double yaw = std::atan2(f.y(), f.x()), pitch = std::asin(std::max(-1.0, std::min(1.0, f.z())));
  // Roll of the start pose relative to an unrolled look-at frame.
  const Eigen::Matrix3d r0 = lookAt(eye, eye + f, 0.0).topLeftCorner<3, 3>();
  const Eigen::Matrix3d rel = r0.transpose() * start.topLeftCorner<3, 3>();
  double roll = std::atan2(rel(1, 0), rel(0, 0));
  // Mean drift of this clip plus OU fluctuations around it.
  const double heading = rng.uniform(0, 2 * 3.14159265358979323846);
  const double speed = p.speed * rng.uniform(0.3, 1.6);
  const Eigen::Vector3d v_mean(speed * std::cos(heading), speed * std::sin(heading), 0.0);
  Eigen::Vector3d vel = v_mean + Eigen::Vector3d(rng.normal(), rng.normal(), 0.3 * rng.normal()) * (0.5 * p.speed);
  const double w_mean = rng.normal(0, p.yaw_rate_deg) * kDeg;
  double w_yaw = w_mean, w_pitch = rng.normal(0, 0.3 * p.yaw_rate_deg) * kDeg;
  for (int k = 1; k < frames; ++k) {
    vel = v_mean + a * (vel - v_mean) +
          b * 0.5 * p.speed * Eigen::Vector3d(rng.normal(), rng.normal(), 0.3 * rng.normal());
    w_yaw = w_mean + a * (w_yaw - w_mean) + b * 0.5 * p.yaw_rate_deg * kDeg * rng.normal();
    w_pitch = a * w_pitch + b * 0.3 * p.yaw_rate_deg * kDeg * rng.normal();
    Eigen::Vector3d next = eye + vel * dt;
    if (next.z() < p.min_height || next.z() > p.max_height) {
      vel.z() = -vel.z();
      next.z() = eye.z();
    }
    if (!scene.isFree(next, 0.8 * p.clearance)) {
      vel = -vel; // turn back instead of walking into furniture
      next = eye;
    }
    eye = next;
    yaw += w_yaw * dt;
    pitch = std::min(p.max_pitch_deg * kDeg + 0.1, std::max(p.min_pitch_deg * kDeg - 0.1, pitch + w_pitch * dt));
    roll = 0.97 * roll + rng.normal(0, 0.1) * kDeg;
    const Eigen::Vector3d tremor = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * p.tremor_m;
    const double tr = p.tremor_deg * kDeg;
    poses.push_back(
        poseFrom(eye + tremor, yaw + tr * rng.normal(), pitch + tr * rng.normal(), roll + tr * rng.normal()));
  }
  return poses;
}

} // namespace synth
} // namespace pcl_dgr
