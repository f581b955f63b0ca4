#pragma once
/// @file Deterministic random numbers for the synthetic data generator.
///
/// The standard distributions (std::uniform_real_distribution, std::normal_distribution, ...) are
/// implementation-defined, so the same seed gives different scenes with libstdc++ and libc++. Every
/// distribution here is written out explicitly. Two kinds of generators exist:
///  * Rng: a sequential SplitMix64 stream, used where the order of draws is fixed (scene layout,
///    camera paths), and
///  * counterUniform()/counterNormal(): a pure function of (key, counter), used inside parallel
///    loops (per ray, per pixel) so that results do not depend on the number of threads.

#include <pcl_dgr/core/random.h>

#include <cmath>
#include <cstdint>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {

// splitMix64() and splitMix64Next() are pcl_dgr's one mixer (pcl_dgr/splitmix64.h, included by
// core/random.h).

/// @brief Hash of up to four 64-bit words; used to derive independent keys such as
/// (dataset seed, scene, fragment, frame). Order matters: hashKey(a, b) != hashKey(b, a).
inline std::uint64_t hashKey(std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0, std::uint64_t d = 0)
{
  std::uint64_t h = splitMix64(a ^ 0x6A09E667F3BCC908ull);
  h = splitMix64(h ^ b);
  h = splitMix64(h ^ (c + 0x3C6EF372FE94F82Bull));
  return splitMix64(h ^ (d + 0xA54FF53A5F1D36F1ull));
}

/// @brief Maps 64 random bits to a double in [0, 1) with 53 random bits.
inline double bitsToUnit(std::uint64_t bits) { return static_cast<double>(bits >> 11) * (1.0 / 9007199254740992.0); }

/// @brief Uniform number in [0, 1) that depends only on (key, counter).
inline double counterUniform(std::uint64_t key, std::uint64_t counter)
{
  return bitsToUnit(splitMix64(key ^ splitMix64(counter + 0xD1B54A32D192ED03ull)));
}

/// @brief Inverse of the standard normal CDF (Acklam's rational approximation, relative error
/// below 1.2e-9). The central 95 % needs no transcendental function, which makes it cheaper than
/// Box-Muller inside per-pixel loops.
inline double normalQuantile(double p)
{
  static const double a[6] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                              1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[5] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                              6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[6] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                              -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[4] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                              3.754408661907416e+00};
  const double lo = 0.02425;
  if (p < lo) {
    const double q = std::sqrt(-2.0 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  if (p > 1.0 - lo) {
    const double q = std::sqrt(-2.0 * std::log(1.0 - p));
    return -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
}

/// @brief Standard normal number that depends only on (key, counter).
inline double counterNormal(std::uint64_t key, std::uint64_t counter)
{
  // Mid-point of one of 2^53 cells: strictly inside (0, 1), so the quantile stays finite.
  const double u = (static_cast<double>(splitMix64(key ^ splitMix64(counter + 0x8CB92BA72F3D8DD7ull)) >> 11) + 0.5) *
                   (1.0 / 9007199254740992.0);
  return normalQuantile(u);
}

/// @brief Sequential generator (SplitMix64 stream) with explicitly implemented distributions.
class Rng {
public:
  /// @brief Starts the stream of `seed`.
  explicit Rng(std::uint64_t seed) : state_(splitMix64(seed ^ 0x243F6A8885A308D3ull)) {}

  /// @brief Next raw 64-bit value.
  std::uint64_t next() { return splitMix64Next(state_); }

  /// @brief Uniform double in [0, 1).
  double uniform() { return bitsToUnit(next()); }

  /// @brief Uniform double in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  /// @brief Uniform integer in [lo, hi] (inclusive) by multiply-shift; the bias is below 2^-32.
  int uniformInt(int lo, int hi)
  {
    if (hi <= lo)
      return lo;
    const std::uint64_t n = static_cast<std::uint64_t>(hi - lo) + 1;
    return lo + static_cast<int>((static_cast<unsigned __int128>(next()) * n) >> 64);
  }

  /// @brief True with probability p.
  bool bernoulli(double p) { return uniform() < p; }

  /// @brief Standard normal number (Box-Muller, cosine branch only, so the stream position does
  /// not depend on a cached second value).
  double normal()
  {
    const double u1 = 1.0 - uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

  /// @brief Normal number with the given mean and standard deviation.
  double normal(double mean, double sigma) { return mean + sigma * normal(); }

  /// @brief A key for a child stream or a counter-based generator; advances this stream.
  std::uint64_t fork() { return next(); }

private:
  std::uint64_t state_;
};

} // namespace synth
} // namespace pcl_dgr

PCL_DGR_API_END
