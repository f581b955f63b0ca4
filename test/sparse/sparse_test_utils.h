#pragma once
// Helpers shared by the sparse-engine tests: random coordinates and features, losses in double,
// central finite differences.
#include <catch2/catch.hpp>

#include <pcl_dgr/sparse/convolution.h>
#include <pcl_dgr/sparse/sparse_tensor.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <set>
#include <vector>

namespace sparse_test {

using pcl_dgr::sparse::FeatureMatrix;

/// n unique random coordinates in [-range, range]^D (row-major), deterministic for a seed.
inline std::vector<int32_t> randomUniqueCoords(int D, int n, int range, uint64_t seed)
{
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int32_t> u(-range, range);
  std::set<std::vector<int32_t>> seen;
  std::vector<int32_t> out;
  while (static_cast<int>(seen.size()) < n) {
    std::vector<int32_t> c(static_cast<size_t>(D));
    for (auto& v : c)
      v = u(rng);
    if (seen.insert(c).second)
      out.insert(out.end(), c.begin(), c.end());
  }
  return out;
}

/// Random features, uniform in [-scale, scale].
inline FeatureMatrix randomFeatures(int64_t n, int c, uint64_t seed, float scale = 1.0f)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-scale, scale);
  FeatureMatrix f(n, c);
  for (Eigen::Index i = 0; i < f.size(); ++i)
    f.data()[i] = u(rng);
  return f;
}

/// sum(y .* r) accumulated in double: a scalar loss whose gradient w.r.t. y is r.
inline double dotLoss(const FeatureMatrix& y, const FeatureMatrix& r)
{
  REQUIRE(y.rows() == r.rows());
  REQUIRE(y.cols() == r.cols());
  double s = 0;
  for (Eigen::Index i = 0; i < y.size(); ++i)
    s += static_cast<double>(y.data()[i]) * r.data()[i];
  return s;
}

/// Central difference of loss() w.r.t. *x.
inline double centralDifference(float* x, float eps, const std::function<double()>& loss)
{
  const float saved = *x;
  *x = saved + eps;
  const double lp = loss();
  *x = saved - eps;
  const double lm = loss();
  *x = saved;
  // The actual step is what float rounding made of saved +- eps.
  const double h = (static_cast<double>(saved + eps) - static_cast<double>(saved - eps));
  return (lp - lm) / h;
}

/// |a - b| / max(1, |a|, |b|)
inline double relErr(double a, double b) { return std::abs(a - b) / std::max({1.0, std::abs(a), std::abs(b)}); }

/// A convolution's settings in one call (the tests build many).
inline pcl_dgr::sparse::ConvolutionSpec spec(int D, int cin, int cout, int k, int stride, bool transposed = false,
                                             bool bias = false)
{
  pcl_dgr::sparse::ConvolutionSpec s;
  s.dimension = D;
  s.in_channels = cin;
  s.out_channels = cout;
  s.kernel_size = k;
  s.stride = stride;
  s.transposed = transposed;
  s.bias = bias;
  return s;
}

} // namespace sparse_test
