#pragma once
// Real-data fixtures for the registration tests: clouds voxelised and described once per file, and
// seeded random rigid motions of the source with the ground truth adjusted.
#include "test_support.h"

#include <pcl_dgr/core/random.h>
#include <pcl_dgr/frontend/fpfh_features.h>
#include <pcl_dgr/frontend/voxel_downsample.h>
#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/io/point_cloud_io.h>

#include <pcl/common/transforms.h>
#include <pcl/point_types.h>

#include <map>
#include <string>

namespace pcl_dgr_test {

struct PreparedCloud {
  pcl::PointCloud<pcl::PointXYZ>::Ptr voxels;
  pcl::PointCloud<pcl::FPFHSignature33>::Ptr features;
};

/// Voxelised cloud and its FPFH at `voxel` (radii 2v / 5v), cached per (path, voxel).
inline const PreparedCloud& prepared(const std::string& path, double voxel)
{
  static std::map<std::pair<std::string, double>, PreparedCloud> cache;
  const auto key = std::make_pair(path, voxel);
  auto it = cache.find(key);
  if (it != cache.end())
    return it->second;
  const auto full = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(path);
  const pcl::Indices keep = pcl_dgr::frontend::voxelDownsampleIndices(*full, voxel);
  PreparedCloud pc;
  pc.voxels = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>(*full, keep);
  pc.features =
      pcl_dgr::frontend::computeFpfh<pcl::PointXYZ>(pc.voxels, pcl_dgr::frontend::FpfhOptions::forVoxelSize(voxel));
  return cache.emplace(key, pc).first->second;
}

/// A file's points as read, cached per path (for tests that move or voxelise them themselves).
inline const pcl::PointCloud<pcl::PointXYZ>::Ptr& rawCloud(const std::string& path)
{
  static std::map<std::string, pcl::PointCloud<pcl::PointXYZ>::Ptr> cache;
  auto it = cache.find(path);
  if (it == cache.end())
    it = cache.emplace(path, pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(path)).first;
  return it->second;
}

/// A rotation uniform over SO(3) and a translation of up to `max_translation`, from a seed.
inline Eigen::Matrix4d randomMotion(std::uint64_t seed, double max_translation = 1.0)
{
  pcl_dgr::core::CounterRng rng(seed, 77);
  auto gauss = [&]() {
    const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  };
  Eigen::Quaterniond q(gauss(), gauss(), gauss(), gauss());
  q.normalize();
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = q.toRotationMatrix();
  M.topRightCorner<3, 1>() =
      max_translation * Eigen::Vector3d(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
  return M;
}

/// The source moved by M; the ground truth of the moved pair is T M^-1.
inline pcl::PointCloud<pcl::PointXYZ>::Ptr moved(const pcl::PointCloud<pcl::PointXYZ>& cloud, const Eigen::Matrix4d& M)
{
  auto out = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::transformPointCloud(cloud, *out, M.cast<float>());
  return out;
}

inline std::vector<pcl_dgr::io::RegistrationPair> pairList(const std::string& relative)
{
  return pcl_dgr::io::readPairList(dataFile(relative));
}

} // namespace pcl_dgr_test
