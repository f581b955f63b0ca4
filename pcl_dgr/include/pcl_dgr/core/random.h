#pragma once
/// @file Counter-based random numbers: a stream per (seed, counter), so parallel loops draw the
/// same numbers whatever the thread count and schedule.

#include <pcl_dgr/splitmix64.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace core {

/// @brief A small generator whose stream is fixed by (seed, counter). Deterministic on every
/// platform, unlike the standard distributions.
class CounterRng {
public:
  CounterRng(std::uint64_t seed, std::uint64_t counter)
      : state_(splitMix64(seed ^ splitMix64(counter + 0x632BE59BD9B4E019ull)))
  {}

  /// @brief Next raw 64-bit value.
  std::uint64_t next() { return splitMix64Next(state_); }

  /// @brief Uniform integer in [0, n) by multiply-shift (bias below 2^-32 for n < 2^32).
  std::uint64_t uniformIndex(std::uint64_t n)
  {
    return static_cast<std::uint64_t>((static_cast<unsigned __int128>(next()) * n) >> 64);
  }

  /// @brief Uniform double in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }

private:
  std::uint64_t state_;
};

/// @brief A standard normal draw (Box-Muller, one of the pair).
inline double gaussian(CounterRng& rng)
{
  const double u1 = std::max(rng.uniform(), 1e-300), u2 = rng.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

/// @brief A rotation drawn uniformly over SO(3): a normalised quaternion of four normal draws.
inline Eigen::Matrix3d uniformRotation(CounterRng& rng)
{
  Eigen::Quaterniond q(gaussian(rng), gaussian(rng), gaussian(rng), gaussian(rng));
  q.normalize();
  return q.toRotationMatrix();
}

/// @brief 0, 1, ..., n - 1 in an order drawn uniformly (Fisher-Yates): an epoch's order of the
/// training items, fixed by the generator's (seed, counter).
inline std::vector<std::size_t> shuffledIndices(std::size_t n, CounterRng& rng)
{
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  for (std::size_t i = n; i > 1; --i)
    std::swap(order[i - 1], order[rng.uniformIndex(i)]);
  return order;
}

} // namespace core
} // namespace pcl_dgr

PCL_DGR_API_END
