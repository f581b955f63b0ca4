#pragma once
/// @file SplitMix64, the one 64-bit mixer of every room (random streams, hashed subsets, weight
/// initialisation). Header-only and free of dependencies, so the lowest room can use it.

#include <cstdint>

namespace pcl_dgr {

/// @brief SplitMix64's finaliser of x + the golden-ratio increment: a bijective 64-bit mix with
/// good avalanche.
inline std::uint64_t splitMix64(std::uint64_t x)
{
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// @brief The next value of the SplitMix64 stream whose state is `state` (advanced by one step).
inline std::uint64_t splitMix64Next(std::uint64_t& state)
{
  const std::uint64_t z = splitMix64(state);
  state += 0x9E3779B97F4A7C15ull;
  return z;
}

} // namespace pcl_dgr
