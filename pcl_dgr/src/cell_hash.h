#pragma once
// The hash of a 3-D integer cell for the library's hashed neighbour grids (core::RadiusGrid, the
// front end's radius neighbourhoods). It places cells in open-addressing tables only: every
// grid orders its points by the cells themselves, so no result depends on it.

#include <cstdint>

namespace pcl_dgr {
namespace detail {

inline std::uint64_t hashCell3(std::int64_t x, std::int64_t y, std::int64_t z)
{
  std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull;
  h ^= static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
  h ^= static_cast<std::uint64_t>(z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
  return h ^ (h >> 29);
}

} // namespace detail
} // namespace pcl_dgr
