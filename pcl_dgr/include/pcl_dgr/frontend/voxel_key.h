#pragma once
/// @file Integer voxel coordinates, shared by downsampling and the 6D network input.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief Largest |floor(p / v)| the voxel grid accepts: integer voxel coordinates are 32-bit, here
/// and in the network's 6D grid.
constexpr double kMaxVoxelIndex = 1073741824.0; // 2^30

/// @brief The integer voxel floor(p / v) of a point (coordinates already divided by v, each within
/// kMaxVoxelIndex: callers check, the cast of a larger value would be undefined).
struct VoxelKey {
  std::int32_t x = 0, y = 0, z = 0;

  /// @brief floor() in double, as the reference (which divides in float64 "for accuracy").
  static VoxelKey of(double sx, double sy, double sz)
  {
    return {static_cast<std::int32_t>(std::floor(sx)), static_cast<std::int32_t>(std::floor(sy)),
            static_cast<std::int32_t>(std::floor(sz))};
  }
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
};

struct VoxelKeyHash {
  std::size_t operator()(const VoxelKey& k) const
  {
    std::uint64_t h = static_cast<std::uint32_t>(k.x);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(k.y);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(k.z);
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

/// @brief The set of occupied voxels, by open addressing on a power-of-two table (kept under half
/// full): the downsampling loop asks it once per input point, where std::unordered_set paid a
/// modulo and a node allocation.
class VoxelSet {
public:
  explicit VoxelSet(std::size_t expected = 16)
  {
    std::size_t capacity = 32;
    while (capacity < 2 * expected)
      capacity *= 2;
    slots_.resize(capacity);
  }
  /// @brief Adds the key; true if it was not there yet.
  bool insert(const VoxelKey& key)
  {
    if (2 * (size_ + 1) > slots_.size())
      grow();
    return place(key);
  }
  std::size_t size() const { return size_; }

private:
  struct Slot {
    VoxelKey key;
    bool used = false;
  };
  bool place(const VoxelKey& key)
  {
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t s = VoxelKeyHash()(key) & mask;; s = (s + 1) & mask) {
      Slot& slot = slots_[s];
      if (!slot.used) {
        slot.key = key;
        slot.used = true;
        ++size_;
        return true;
      }
      if (slot.key == key)
        return false;
    }
  }
  void grow()
  {
    std::vector<Slot> old(slots_.size() * 2);
    old.swap(slots_);
    size_ = 0;
    for (const Slot& slot : old)
      if (slot.used)
        place(slot.key);
  }
  std::vector<Slot> slots_;
  std::size_t size_ = 0;
};
} // namespace frontend
} // namespace pcl_dgr

PCL_DGR_API_END
