#include <pcl_dgr/frontend/voxel_downsample.h>
#include <pcl_dgr/frontend/voxel_key.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl_dgr {
namespace frontend {

namespace {

// The voxel of a point, or false if it is not finite; `beyond` is set when it lies outside the grid.
inline bool voxelOf(const float* p, double voxel_size, VoxelKey& key, bool& beyond)
{
  if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
    return false;
  const double sx = double(p[0]) / voxel_size, sy = double(p[1]) / voxel_size, sz = double(p[2]) / voxel_size;
  if (std::abs(sx) > kMaxVoxelIndex || std::abs(sy) > kMaxVoxelIndex || std::abs(sz) > kMaxVoxelIndex) {
    beyond = true;
    return false;
  }
  key = VoxelKey::of(sx, sy, sz);
  return true;
}

} // namespace

pcl::Indices voxelDownsampleIndices(const PointView& cloud, double voxel_size)
{
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size))
    throw std::invalid_argument("voxel size must be a positive number");
  const std::size_t n = cloud.size;
  // Each block finds the first point of each voxel within itself, in parallel; a serial pass over
  // the blocks in input order then keeps those whose voxel no earlier block had. The result is
  // the first point per voxel in input order whatever the block and thread counts.
  constexpr std::size_t kBlock = 65536;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  std::vector<pcl::Indices> block_kept(blocks);
  std::vector<std::size_t> block_beyond(blocks, std::numeric_limits<std::size_t>::max());
#pragma omp parallel for schedule(dynamic, 1) if (blocks > 1)
  for (std::int64_t b = 0; b < static_cast<std::int64_t>(blocks); ++b) {
    const std::size_t first = static_cast<std::size_t>(b) * kBlock, last = std::min(n, first + kBlock);
    VoxelSet seen((last - first) / 16 + 16);
    pcl::Indices& kept = block_kept[static_cast<std::size_t>(b)];
    for (std::size_t i = first; i < last; ++i) {
      VoxelKey key;
      bool beyond = false;
      if (!voxelOf(cloud.data + i * cloud.stride, voxel_size, key, beyond)) {
        if (beyond) {
          block_beyond[static_cast<std::size_t>(b)] = i;
          break;
        }
        continue;
      }
      if (seen.insert(key))
        kept.push_back(static_cast<pcl::index_t>(i));
    }
  }
  const std::size_t first_beyond =
      blocks ? *std::min_element(block_beyond.begin(), block_beyond.end()) : std::numeric_limits<std::size_t>::max();
  if (first_beyond != std::numeric_limits<std::size_t>::max())
    throw std::invalid_argument("point " + std::to_string(first_beyond) +
                                " lies beyond the voxel grid at this voxel size (" + std::to_string(voxel_size) +
                                " m)");
  if (blocks <= 1)
    return blocks ? std::move(block_kept.front()) : pcl::Indices{};
  pcl::Indices kept;
  std::size_t candidates = 0;
  for (const auto& k : block_kept)
    candidates += k.size();
  VoxelSet seen(candidates / 2 + 16);
  kept.reserve(candidates);
  for (const auto& block : block_kept)
    for (const pcl::index_t i : block) {
      VoxelKey key;
      bool beyond = false;
      voxelOf(cloud.data + static_cast<std::size_t>(i) * cloud.stride, voxel_size, key, beyond);
      if (seen.insert(key))
        kept.push_back(i);
    }
  return kept;
}

} // namespace frontend
} // namespace pcl_dgr
