#pragma once
// What the multi-way tools share: fragment lists, trajectory files, the fused cloud and the
// relative pose errors of ground-truth pairs.
#include <pcl_dgr/frontend/voxel_downsample.h>
#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/evaluation/trajectory_error.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <filesystem>
#include <fstream>
#include <regex>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl_dgr_cli {

/// Paths of a fragment list (one per line, '#' comments, relative to the list's folder).
inline std::vector<std::string> readFragmentList(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error("cannot open fragment list '" + path + "'");
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::vector<std::string> files;
  std::string line;
  while (std::getline(in, line)) {
    line.erase(0, line.find_first_not_of(" \t\r"));
    line.erase(line.find_last_not_of(" \t\r") + 1);
    if (line.empty() || line[0] == '#')
      continue;
    const std::filesystem::path p(line);
    files.push_back(p.is_absolute() ? p.string() : (folder / p).string());
  }
  return files;
}

/// Poses as a trajectory log: one `k k n` entry per placed fragment.
inline void writeTrajectory(const std::string& path, const std::vector<Eigen::Matrix4d>& poses,
                            const std::vector<char>& placed)
{
  std::vector<pcl_dgr::io::GtLogEntry> entries;
  for (std::size_t k = 0; k < poses.size(); ++k)
    if (placed[k])
      entries.push_back({static_cast<int>(k), static_cast<int>(k), static_cast<int>(poses.size()), poses[k]});
  pcl_dgr::io::writeGtLog(path, entries);
}

/// A colour per fragment: golden-ratio hues, so neighbours in the sequence differ.
inline void fragmentColour(std::size_t k, std::uint8_t& r, std::uint8_t& g, std::uint8_t& b)
{
  const double h = std::fmod(0.5 + 0.61803398875 * static_cast<double>(k), 1.0) * 6.0;
  const double x = 1.0 - std::abs(std::fmod(h, 2.0) - 1.0);
  double rgb[3] = {0, 0, 0};
  const int sector = static_cast<int>(h);
  const int hi[6] = {0, 1, 1, 2, 2, 0}, lo[6] = {1, 0, 2, 1, 0, 2};
  rgb[hi[sector]] = 1.0;
  rgb[lo[sector]] = x;
  r = static_cast<std::uint8_t>(40 + 215 * rgb[0]);
  g = static_cast<std::uint8_t>(40 + 215 * rgb[1]);
  b = static_cast<std::uint8_t>(40 + 215 * rgb[2]);
}

/// The placed fragments in the frame of the first, coloured per fragment, one point per voxel.
template <typename PointT>
pcl::PointCloud<pcl::PointXYZRGB>::Ptr
fuseFragments(const std::vector<typename pcl::PointCloud<PointT>::Ptr>& fragments,
              const std::vector<Eigen::Matrix4d>& poses, const std::vector<char>& placed, double voxel)
{
  pcl::PointCloud<pcl::PointXYZRGB> all;
  for (std::size_t k = 0; k < fragments.size(); ++k) {
    if (!placed[k])
      continue;
    std::uint8_t r, g, b;
    fragmentColour(k, r, g, b);
    const Eigen::Matrix3f R = poses[k].topLeftCorner<3, 3>().cast<float>();
    const Eigen::Vector3f t = poses[k].topRightCorner<3, 1>().cast<float>();
    for (const PointT& p : *fragments[k]) {
      pcl::PointXYZRGB q;
      q.getVector3fMap() = R * p.getVector3fMap() + t;
      q.r = r;
      q.g = g;
      q.b = b;
      all.push_back(q);
    }
  }
  const pcl::Indices keep = pcl_dgr::frontend::voxelDownsampleIndices(all, voxel);
  return pcl::make_shared<pcl::PointCloud<pcl::PointXYZRGB>>(all, keep);
}

/// The error of one ground-truth pair of a gt.log.
struct PairError {
  int gt_i = 0, gt_j = 0;
  bool placed = false;
  double rotation_error_deg = 0, translation_error_m = 0;
  bool success(const pcl_dgr::evaluation::SuccessRule& rule = pcl_dgr::evaluation::SuccessRule::threeDMatch()) const
  {
    return placed && rule.accepts({rotation_error_deg, translation_error_m});
  }
};

/// Index of each file in the numbering of a 3DMatch gt.log: K of `cloud_bin_K` in the file name,
/// else the position in the list.
inline std::vector<int> gtLogIds(const std::vector<std::string>& files)
{
  std::vector<int> ids;
  const std::regex bin("cloud_bin_([0-9]+)");
  bool all_named = true;
  for (const std::string& f : files) {
    std::smatch m;
    const std::string name = std::filesystem::path(f).filename().string();
    if (std::regex_search(name, m, bin))
      ids.push_back(std::stoi(m[1]));
    else
      all_named = false;
  }
  if (!all_named) {
    ids.clear();
    for (std::size_t k = 0; k < files.size(); ++k)
      ids.push_back(static_cast<int>(k));
  }
  return ids;
}

/// Relative pose error of every gt.log entry whose two fragments are among `files`
/// (T_ij maps j into i; the estimate is T_i^{-1} T_j).
inline std::vector<PairError> relativeErrors(const std::vector<std::string>& files,
                                             const std::vector<Eigen::Matrix4d>& poses, const std::vector<char>& placed,
                                             const std::vector<pcl_dgr::io::GtLogEntry>& gt_log)
{
  const std::vector<int> ids = gtLogIds(files);
  auto find = [&](int id) {
    for (std::size_t k = 0; k < ids.size(); ++k)
      if (ids[k] == id)
        return static_cast<int>(k);
    return -1;
  };
  std::vector<PairError> errors;
  for (const auto& e : gt_log) {
    const int a = find(e.i), b = find(e.j);
    if (a < 0 || b < 0)
      continue;
    PairError p;
    p.gt_i = e.i;
    p.gt_j = e.j;
    p.placed = placed[static_cast<std::size_t>(a)] && placed[static_cast<std::size_t>(b)];
    if (p.placed) {
      const auto [re, te] = pcl_dgr::evaluation::poseError(
          poses[static_cast<std::size_t>(a)].inverse() * poses[static_cast<std::size_t>(b)], e.transform);
      p.rotation_error_deg = re;
      p.translation_error_m = te;
    }
    errors.push_back(p);
  }
  return errors;
}

} // namespace pcl_dgr_cli
