#include "benchmark/benchmark_data.h"

#include <pcl_dgr/core/random.h>
#include <pcl_dgr/frontend/fpfh_features.h>
#include <pcl_dgr/frontend/voxel_downsample.h>
#include <pcl/common/transforms.h>
#include <pcl_dgr/io/point_cloud_io.h>

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace pcl_dgr_bench {

namespace {
double secondsSince(std::chrono::steady_clock::time_point t)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
} // namespace

CloudCache::CloudCache(const pcl_dgr::frontend::FrontEndOptions& front_end, int feature_threads) : front_end_(front_end)
{
  front_end_.threads = feature_threads > 0 ? static_cast<unsigned>(feature_threads) : 0u;
}

std::shared_ptr<const Cloud> CloudCache::raw(const std::string& path, double* load_seconds)
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = raw_.find(path);
    if (it != raw_.end()) {
      *load_seconds = 0.0;
      return it->second;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::shared_ptr<const Cloud> cloud = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(path);
  *load_seconds = secondsSince(t0);
  std::lock_guard<std::mutex> lock(mutex_);
  return raw_.emplace(path, std::move(cloud)).first->second;
}

pcl_dgr::frontend::CloudScale CloudCache::scale(const std::string& path)
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = scales_.find(path);
    if (it != scales_.end())
      return it->second;
  }
  double load_seconds = 0.0;
  const pcl_dgr::frontend::CloudScale s = pcl_dgr::frontend::measureCloudScale(*raw(path, &load_seconds));
  std::lock_guard<std::mutex> lock(mutex_);
  return scales_.emplace(path, s).first->second;
}

std::shared_ptr<const PreparedCloud> CloudCache::get(const std::string& path, const Eigen::Matrix4d& motion)
{
  const bool moved = !motion.isIdentity();
  if (!moved) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = clouds_.find(path);
    if (it != clouds_.end())
      return it->second;
  }
  auto pc = std::make_shared<PreparedCloud>();
  pc->path = path;
  const std::shared_ptr<const Cloud> file = raw(path, &pc->load_seconds);
  pc->raw_points = file->size();
  Cloud::ConstPtr input = file;
  if (moved) {
    auto m = pcl::make_shared<Cloud>();
    pcl::transformPointCloud(*file, *m, motion.cast<float>());
    input = m;
  }
  auto t0 = std::chrono::steady_clock::now();
  const pcl::Indices keep = front_end_.downsample
                                ? pcl_dgr::frontend::voxelDownsampleIndices(*input, front_end_.voxel_size)
                                : pcl_dgr::frontend::finiteIndices(*input);
  pc->voxels = pcl::make_shared<Cloud>(*input, keep);
  pc->voxelize_seconds = secondsSince(t0);
  t0 = std::chrono::steady_clock::now();
  pc->features =
      pcl_dgr::frontend::computeFpfh<pcl::PointXYZ>(pc->voxels, front_end_.fpfh(), &pc->valid, &pc->descriptors);
  pc->feature_seconds = secondsSince(t0);
  if (moved)
    return pc;
  std::lock_guard<std::mutex> lock(mutex_);
  return clouds_.emplace(path, std::move(pc)).first->second;
}

Eigen::Matrix4d randomMotion(std::uint64_t seed, std::uint64_t pair_index, int k, double max_translation)
{
  pcl_dgr::core::CounterRng rng(seed, pair_index * 1000003ull + static_cast<std::uint64_t>(k));
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = pcl_dgr::core::uniformRotation(rng);
  for (int d = 0; d < 3; ++d)
    M(d, 3) = max_translation * (2.0 * rng.uniform() - 1.0);
  return M;
}

std::vector<Problem> makeProblems(const std::vector<pcl_dgr::io::RegistrationPair>& pairs, int rotations,
                                  std::uint64_t seed, double max_translation, bool include_unrotated)
{
  std::vector<Problem> problems;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const auto& p = pairs[i];
    for (int k = include_unrotated ? -1 : 0; k < rotations; ++k) {
      Problem pr;
      pr.pair_name = p.name;
      pr.rotation = k;
      pr.source_path = p.source_path;
      pr.target_path = p.target_path;
      if (k >= 0)
        pr.motion = randomMotion(seed, i, k, max_translation);
      pr.ground_truth = p.ground_truth * pr.motion.inverse();
      problems.push_back(pr);
    }
  }
  return problems;
}

std::map<std::pair<std::string, std::string>, double> readOverlaps(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
    throw pcl_dgr::io::IoError("cannot open overlap list '" + path + "'");
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  std::map<std::pair<std::string, std::string>, double> out;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string s, t;
    double o;
    if (line.empty() || line[0] == '#' || !(ss >> s >> t >> o))
      continue;
    auto resolve = [&](const std::string& p) {
      return std::filesystem::path(p).is_absolute() ? p : (base / p).lexically_normal().string();
    };
    out[{resolve(s), resolve(t)}] = o;
  }
  return out;
}

} // namespace pcl_dgr_bench
