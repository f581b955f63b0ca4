// Open3D 0.16 peers (Debian libopen3d-dev), compiled only when Open3D is found.
#include "benchmark/benchmark_methods.h"

#ifdef PCL_DGR_HAVE_OPEN3D
#include <open3d/Open3D.h>
#endif

#include <chrono>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <stdexcept>

namespace pcl_dgr_bench {

#ifdef PCL_DGR_HAVE_OPEN3D
namespace {

namespace reg = open3d::pipelines::registration;
using Clock = std::chrono::steady_clock;

// Points with a valid descriptor, and their descriptors in Open3D's column-per-point layout.
void toOpen3d(const Cloud& cloud, const PreparedCloud& prepared, open3d::geometry::PointCloud& points,
              reg::Feature& feature)
{
  std::size_t n = 0;
  for (char v : prepared.valid)
    n += v ? 1 : 0;
  points.points_.reserve(n);
  feature.Resize(33, static_cast<int>(n));
  std::size_t k = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!prepared.valid[i])
      continue;
    points.points_.emplace_back(cloud[i].x, cloud[i].y, cloud[i].z);
    feature.data_.col(static_cast<Eigen::Index>(k++)) =
        prepared.descriptors.row(static_cast<Eigen::Index>(i)).transpose().cast<double>();
  }
}

// Open3D's global registration tutorial (0.16, pipelines/global_registration.py): mutual filter,
// distance threshold 1.5 voxels, 3-point samples, edge-length 0.9 and distance checkers,
// confidence 0.999; FGR with maximum correspondence distance 0.5 voxels.
class Open3dMethod : public Method {
public:
  Open3dMethod(std::string name, int max_iterations, bool fgr)
      : name_(std::move(name)), max_iterations_(max_iterations), fgr_(fgr)
  {}
  std::string name() const override { return name_; }
  std::string settings() const override
  {
    if (fgr_)
      return "Open3D FastGlobalRegistrationBasedOnFeatureMatching, tutorial settings (max distance 0.5 voxels)";
    return "Open3D RegistrationRANSACBasedOnFeatureMatching, tutorial settings: mutual filter, 1.5 voxels, n = 3, "
           "edge 0.9 + distance checkers, " +
           std::to_string(max_iterations_) + " iterations, confidence 0.999";
  }
  bool usesGlobalRandomState() const override { return true; }
  MethodOutput run(const MethodInput& in) const override
  {
    open3d::geometry::PointCloud src, tgt;
    reg::Feature fs, ft;
    toOpen3d(*in.moved_source, in.source, src, fs);
    toOpen3d(*in.target.voxels, in.target, tgt, ft);
    open3d::utility::random::Seed(static_cast<int>(in.seed));
    MethodOutput out;
    const auto t0 = Clock::now();
    reg::RegistrationResult r;
    if (fgr_) {
      r = reg::FastGlobalRegistrationBasedOnFeatureMatching(
          src, tgt, fs, ft, reg::FastGlobalRegistrationOption(1.4, false, true, 0.5 * in.voxel_size));
    } else {
      const double dist = 1.5 * in.voxel_size;
      reg::CorrespondenceCheckerBasedOnEdgeLength edge(0.9);
      reg::CorrespondenceCheckerBasedOnDistance distance(dist);
      std::vector<std::reference_wrapper<const reg::CorrespondenceChecker>> checkers = {edge, distance};
      r = reg::RegistrationRANSACBasedOnFeatureMatching(src, tgt, fs, ft, true, dist,
                                                        reg::TransformationEstimationPointToPoint(false), 3, checkers,
                                                        reg::RANSACConvergenceCriteria(max_iterations_, 0.999));
    }
    out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    out.timings.add("registration", out.seconds);
    out.transform = r.transformation_;
    out.converged = !r.correspondence_set_.empty() && r.fitness_ > 0.0;
    out.path = fgr_ ? "fgr" : "ransac";
    return out;
  }

private:
  std::string name_;
  int max_iterations_;
  bool fgr_;
};

} // namespace

bool open3dAvailable() { return true; }

bool runOpen3dFromFiles(const std::string& name, const std::string& source_path, const std::string& target_path,
                        double voxel_size, std::uint64_t seed, int threads, Eigen::Matrix4d& transform,
                        pcl_dgr::core::StageTimings& timings)
{
#ifdef _OPENMP
  omp_set_num_threads(threads);
#else
  (void)threads;
#endif
  auto t = Clock::now();
  auto lap = [&](const char* stage) {
    timings.add(stage, std::chrono::duration<double>(Clock::now() - t).count());
    t = Clock::now();
  };
  open3d::geometry::PointCloud src, tgt;
  if (!open3d::io::ReadPointCloud(source_path, src) || !open3d::io::ReadPointCloud(target_path, tgt))
    throw std::runtime_error("Open3D cannot read '" + source_path + "' or '" + target_path + "'");
  lap("read");
  // Open3D's global registration tutorial: normals 2 voxels (30 neighbours), FPFH 5 voxels (100).
  auto prepare = [&](const open3d::geometry::PointCloud& in) {
    auto down = in.VoxelDownSample(voxel_size);
    down->EstimateNormals(open3d::geometry::KDTreeSearchParamHybrid(2.0 * voxel_size, 30));
    auto feature = reg::ComputeFPFHFeature(*down, open3d::geometry::KDTreeSearchParamHybrid(5.0 * voxel_size, 100));
    return std::make_pair(down, feature);
  };
  const auto s = prepare(src), g = prepare(tgt);
  lap("features");
  open3d::utility::random::Seed(static_cast<int>(seed));
  reg::RegistrationResult r;
  if (name == "o3d_fgr") {
    r = reg::FastGlobalRegistrationBasedOnFeatureMatching(
        *s.first, *g.first, *s.second, *g.second,
        reg::FastGlobalRegistrationOption(1.4, false, true, 0.5 * voxel_size));
  } else {
    const double dist = 1.5 * voxel_size;
    reg::CorrespondenceCheckerBasedOnEdgeLength edge(0.9);
    reg::CorrespondenceCheckerBasedOnDistance distance(dist);
    std::vector<std::reference_wrapper<const reg::CorrespondenceChecker>> checkers = {edge, distance};
    r = reg::RegistrationRANSACBasedOnFeatureMatching(
        *s.first, *g.first, *s.second, *g.second, true, dist, reg::TransformationEstimationPointToPoint(false), 3,
        checkers, reg::RANSACConvergenceCriteria(name == "o3d_ransac_1m" ? 1000000 : 100000, 0.999));
  }
  lap("registration");
  transform = r.transformation_;
  return !r.correspondence_set_.empty() && r.fitness_ > 0.0;
}

std::unique_ptr<Method> makeOpen3dMethod(const std::string& name)
{
  if (name == "o3d_ransac_100k")
    return std::make_unique<Open3dMethod>(name, 100000, false);
  if (name == "o3d_ransac_1m")
    return std::make_unique<Open3dMethod>(name, 1000000, false);
  if (name == "o3d_fgr")
    return std::make_unique<Open3dMethod>(name, 0, true);
  throw std::invalid_argument("unknown Open3D method '" + name + "'");
}

#else

bool open3dAvailable() { return false; }

std::unique_ptr<Method> makeOpen3dMethod(const std::string& name)
{
  throw std::invalid_argument("method '" + name + "' needs Open3D, which this build does not have");
}

bool runOpen3dFromFiles(const std::string& name, const std::string&, const std::string&, double, std::uint64_t, int,
                        Eigen::Matrix4d&, pcl_dgr::core::StageTimings&)
{
  throw std::invalid_argument("method '" + name + "' needs Open3D, which this build does not have");
}

#endif

} // namespace pcl_dgr_bench
