#include <pcl_dgr/frontend/cloud_scale.h>
#include <pcl_dgr/frontend/voxel_key.h>
#include <pcl_dgr/splitmix64.h>

#include <algorithm>
#include <cstdint>

namespace pcl_dgr {
namespace frontend {

namespace {

constexpr std::size_t kScaleSubsetSize = 20000;

std::size_t occupiedCells(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3d& origin, double cell)
{
  VoxelSet cells(points.size() / 4 + 16);
  const double inv = 1.0 / cell;
  for (const auto& p : points)
    cells.insert(VoxelKey::of((p.x() - origin.x()) * inv, (p.y() - origin.y()) * inv, (p.z() - origin.z()) * inv));
  return cells.size();
}

} // namespace

CloudScale measureCloudScale(const std::vector<Eigen::Vector3f>& all_points)
{
  CloudScale scale;
  scale.num_points = all_points.size();
  if (all_points.size() < 4)
    return scale;

  // A fixed pseudo-random subset (not a stride, which aliases with a scanner's rows) bounds the cost:
  // its median radius is the cloud's, and its sampling voxel is the cloud's times sqrt(N / subset).
  const std::vector<Eigen::Vector3f>* used = &all_points;
  std::vector<Eigen::Vector3f> subset;
  if (all_points.size() > kScaleSubsetSize) {
    const double keep = static_cast<double>(kScaleSubsetSize) / static_cast<double>(all_points.size());
    const auto threshold = static_cast<std::uint64_t>(keep * 18446744073709551615.0);
    subset.reserve(kScaleSubsetSize + kScaleSubsetSize / 8);
    for (std::size_t i = 0; i < all_points.size(); ++i)
      if (splitMix64(i) < threshold)
        subset.push_back(all_points[i]);
    used = &subset;
  }
  const std::vector<Eigen::Vector3f>& points = *used;
  if (points.size() < 4)
    return scale;

  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d lo = points.front().cast<double>(), hi = lo;
  for (const auto& p : points) {
    const Eigen::Vector3d q = p.cast<double>();
    centroid += q;
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  centroid /= static_cast<double>(points.size());
  std::vector<double> radius(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    radius[i] = (points[i].cast<double>() - centroid).norm();
  std::nth_element(radius.begin(), radius.begin() + static_cast<std::ptrdiff_t>(radius.size() / 2), radius.end());
  scale.size = 2.0 * radius[radius.size() / 2];
  if (!(scale.size > 0.0))
    return scale;

  // The area a surface sampled at one point per voxel of side s covers is about N s^2; the cells of
  // side c it occupies number about that area / c^2 once c is well above s. So s = c sqrt(n_c / N).
  // Start near the spacing of a surface of this size (size / sqrt(N)) and coarsen until the
  // cells hold several points each: one or two passes over the points.
  const double n = static_cast<double>(points.size());
  double cell = 2.0 * scale.size / std::sqrt(n);
  for (int step = 0; step < 40; ++step, cell *= 2.0) {
    if ((hi - lo).maxCoeff() / cell > kMaxVoxelIndex)
      continue;
    const double occupied = static_cast<double>(occupiedCells(points, lo, cell));
    if (occupied <= 0.25 * n || occupied < 16.0) {
      scale.sampling_voxel = cell * std::sqrt(occupied / n) * std::sqrt(n / static_cast<double>(all_points.size()));
      break;
    }
  }
  return scale;
}

double chooseVoxelSize(const CloudScale& source, const CloudScale& target, const VoxelChoice& choice)
{
  if (!(source.size > 0.0 && target.size > 0.0 && source.sampling_voxel > 0.0 && target.sampling_voxel > 0.0))
    return 0.0;
  double voxel = std::max(std::max(source.sampling_voxel, target.sampling_voxel),
                          std::min(source.size, target.size) / choice.voxels_across);
  if (choice.preferred_voxel > 0.0 && voxel <= choice.preferred_voxel * choice.snap_ratio &&
      voxel >= choice.preferred_voxel / choice.snap_ratio)
    voxel = choice.preferred_voxel;
  return voxel;
}

} // namespace frontend
} // namespace pcl_dgr
