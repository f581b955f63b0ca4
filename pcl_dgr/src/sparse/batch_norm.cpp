#include <pcl_dgr/sparse/batch_norm.h>

#include <algorithm>
#include <cmath>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_dgr {
namespace sparse {

namespace {
constexpr int64_t kRowChunk = 4096;

// Per-channel sums in double over fixed row chunks combined in chunk order: deterministic for any
// thread count. fn(row, acc) adds one row's terms to acc[0..C).
template <class Fn>
std::vector<double> columnSums(int64_t n, int C, Fn fn)
{
  const int64_t chunks = (n + kRowChunk - 1) / kRowChunk;
  std::vector<double> partial(static_cast<size_t>(chunks * C), 0.0);
  // BN passes are memory bound: threads only pay off on large tensors.
  [[maybe_unused]] const int threads = (chunks > 1 && n * C > (1 << 20)) ? maxThreads() : 1;
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
#endif
  for (int64_t ch = 0; ch < chunks; ++ch) {
    double* acc = partial.data() + ch * C;
    const int64_t r1 = std::min(n, (ch + 1) * kRowChunk);
    for (int64_t i = ch * kRowChunk; i < r1; ++i)
      fn(i, acc);
  }
  std::vector<double> sum(static_cast<size_t>(C), 0.0);
  for (int64_t ch = 0; ch < chunks; ++ch)
    for (int c = 0; c < C; ++c)
      sum[static_cast<size_t>(c)] += partial[static_cast<size_t>(ch * C + c)];
  return sum;
}

template <class Fn>
void forRows(int64_t n, int C, Fn fn)
{
  [[maybe_unused]] const int threads = n * C > (1 << 20) ? maxThreads() : 1;
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
#endif
  for (int64_t i = 0; i < n; ++i)
    fn(i);
}
} // namespace

BatchNorm::BatchNorm(const std::string& name, int channels, float eps, float momentum, bool allocate)
    : weight(name + ".bn.weight", {channels}, true, allocate), bias(name + ".bn.bias", {channels}, true, allocate),
      running_mean(name + ".bn.running_mean", {channels}, false, allocate),
      running_var(name + ".bn.running_var", {channels}, false, allocate), channels_(channels), eps_(eps),
      momentum_(momentum)
{
  if (channels < 1)
    throw std::invalid_argument("BatchNorm '" + name + "': channels must be >= 1");
  if (allocate) {
    std::fill(weight.data(), weight.data() + channels, 1.0f);
    std::fill(running_var.data(), running_var.data() + channels, 1.0f);
  }
}

void BatchNorm::collectParameters(std::vector<Parameter*>& out)
{
  out.push_back(&weight);
  out.push_back(&bias);
  out.push_back(&running_mean);
  out.push_back(&running_var);
}

const FeatureMatrix& BatchNorm::checkedInput(const SparseTensor& x) const
{
  if (x.channels() != channels_)
    throw std::invalid_argument("BatchNorm '" + weight.name() + "': input has " + std::to_string(x.channels()) +
                                " channels, expected " + std::to_string(channels_));
  return x.features();
}

SparseTensor BatchNorm::forward(const SparseTensor& x, bool training, BatchNormCache* cache)
{
  if (!training)
    return forwardEval(x, cache);
  const FeatureMatrix& X = checkedInput(x);
  const int64_t n = X.rows();
  const int C = channels_;
  if (n == 0)
    throw std::invalid_argument("BatchNorm '" + weight.name() + "': training on an empty tensor");
  const float* xp = X.data();
  std::vector<double> mean = columnSums(n, C, [&](int64_t i, double* acc) {
    const float* r = xp + i * C;
    for (int c = 0; c < C; ++c)
      acc[c] += r[c];
  });
  for (double& m : mean)
    m /= static_cast<double>(n);
  std::vector<double> var = columnSums(n, C, [&](int64_t i, double* acc) {
    const float* r = xp + i * C;
    for (int c = 0; c < C; ++c) {
      const double d = r[c] - mean[static_cast<size_t>(c)];
      acc[c] += d * d;
    }
  });
  std::vector<float> inv_std(static_cast<size_t>(C)), meanf(static_cast<size_t>(C));
  for (int c = 0; c < C; ++c) {
    const double vb = var[static_cast<size_t>(c)] / static_cast<double>(n);
    inv_std[static_cast<size_t>(c)] = static_cast<float>(1.0 / std::sqrt(vb + static_cast<double>(eps_)));
    meanf[static_cast<size_t>(c)] = static_cast<float>(mean[static_cast<size_t>(c)]);
    const double vu = n > 1 ? var[static_cast<size_t>(c)] / static_cast<double>(n - 1) : vb;
    running_mean.data()[c] =
        static_cast<float>((1.0 - momentum_) * running_mean.data()[c] + momentum_ * mean[static_cast<size_t>(c)]);
    running_var.data()[c] = static_cast<float>((1.0 - momentum_) * running_var.data()[c] + momentum_ * vu);
  }
  FeatureMatrix xh(n, C), Y(n, C);
  const float* g = weight.cdata();
  const float* b = bias.cdata();
  forRows(n, C, [&](int64_t i) {
    const float* r = xp + i * C;
    float* h = xh.data() + i * C;
    float* y = Y.data() + i * C;
    for (int c = 0; c < C; ++c) {
      h[c] = (r[c] - meanf[static_cast<size_t>(c)]) * inv_std[static_cast<size_t>(c)];
      y[c] = h[c] * g[c] + b[c];
    }
  });
  if (cache) {
    cache->x_hat = std::move(xh);
    cache->inv_std = std::move(inv_std);
    cache->training = true;
  }
  return x.withFeatures(std::move(Y));
}

SparseTensor BatchNorm::forwardEval(const SparseTensor& x, BatchNormCache* cache, bool relu) const
{
  const FeatureMatrix& X = checkedInput(x);
  const int64_t n = X.rows();
  const int C = channels_;
  std::vector<float> inv_std(static_cast<size_t>(C)), scale(static_cast<size_t>(C)), shift(static_cast<size_t>(C));
  for (int c = 0; c < C; ++c) {
    inv_std[static_cast<size_t>(c)] =
        static_cast<float>(1.0 / std::sqrt(static_cast<double>(running_var.data()[c]) + static_cast<double>(eps_)));
    scale[static_cast<size_t>(c)] = inv_std[static_cast<size_t>(c)] * weight.data()[c];
    shift[static_cast<size_t>(c)] = bias.data()[c] - running_mean.data()[c] * scale[static_cast<size_t>(c)];
  }
  FeatureMatrix Y(n, C);
  const float* xp = X.data();
  forRows(n, C, [&](int64_t i) {
    const float* r = xp + i * C;
    float* y = Y.data() + i * C;
    for (int c = 0; c < C; ++c) {
      const float v = r[c] * scale[static_cast<size_t>(c)] + shift[static_cast<size_t>(c)];
      y[c] = (relu && v < 0.0f) ? 0.0f : v;
    }
  });
  if (cache) {
    FeatureMatrix xh(n, C);
    for (int64_t i = 0; i < n; ++i)
      for (int c = 0; c < C; ++c)
        xh(i, c) = (X(i, c) - running_mean.data()[c]) * inv_std[static_cast<size_t>(c)];
    cache->x_hat = std::move(xh);
    cache->inv_std = std::move(inv_std);
    cache->training = false;
  }
  return x.withFeatures(std::move(Y));
}

FeatureMatrix BatchNorm::backward(const FeatureMatrix& grad_output, const BatchNormCache& cache)
{
  const int64_t n = grad_output.rows();
  const int C = channels_;
  if (grad_output.cols() != C || cache.x_hat.rows() != n || cache.x_hat.cols() != C)
    throw std::invalid_argument("BatchNorm '" + weight.name() + "': backward shape mismatch");
  const float* gp = grad_output.data();
  const float* hp = cache.x_hat.data();
  const std::vector<double> sum_g = columnSums(n, C, [&](int64_t i, double* acc) {
    const float* r = gp + i * C;
    for (int c = 0; c < C; ++c)
      acc[c] += r[c];
  });
  const std::vector<double> sum_gh = columnSums(n, C, [&](int64_t i, double* acc) {
    const float* r = gp + i * C;
    const float* h = hp + i * C;
    for (int c = 0; c < C; ++c)
      acc[c] += static_cast<double>(r[c]) * h[c];
  });
  float* dg = weight.grad();
  float* db = bias.grad();
  std::vector<float> k(static_cast<size_t>(C)), mg(static_cast<size_t>(C)), mgh(static_cast<size_t>(C));
  for (int c = 0; c < C; ++c) {
    dg[c] += static_cast<float>(sum_gh[static_cast<size_t>(c)]);
    db[c] += static_cast<float>(sum_g[static_cast<size_t>(c)]);
    k[static_cast<size_t>(c)] = weight.cdata()[c] * cache.inv_std[static_cast<size_t>(c)];
    mg[static_cast<size_t>(c)] = static_cast<float>(sum_g[static_cast<size_t>(c)] / static_cast<double>(n));
    mgh[static_cast<size_t>(c)] = static_cast<float>(sum_gh[static_cast<size_t>(c)] / static_cast<double>(n));
  }
  FeatureMatrix dX(n, C);
  const bool training = cache.training;
  forRows(n, C, [&](int64_t i) {
    const float* r = gp + i * C;
    const float* h = hp + i * C;
    float* d = dX.data() + i * C;
    for (int c = 0; c < C; ++c) {
      const size_t cc = static_cast<size_t>(c);
      d[c] = training ? k[cc] * (r[c] - mg[cc] - h[c] * mgh[cc]) : k[cc] * r[c];
    }
  });
  return dX;
}

} // namespace sparse
} // namespace pcl_dgr
