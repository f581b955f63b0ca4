#include <pcl_dgr/sparse/convolution.h>
#include <pcl_dgr/sparse/gemm.h>

#include <algorithm>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_dgr {
namespace sparse {

namespace {

// Below this many multiply-adds (~50 us of work) a layer runs on one thread: a fork/join with a
// passive wait policy costs tens of microseconds.
constexpr int64_t kParallelWork = int64_t(1) << 20;
// Pairs per weight-gradient task; fixed so that the summation tree does not depend on threads.
constexpr int64_t kGradChunk = 4096;

void transposeInto(const float* W, int a, int b, std::vector<float>& out)
{
  out.resize(static_cast<size_t>(a) * b);
  for (int i = 0; i < a; ++i)
    for (int j = 0; j < b; ++j)
      out[static_cast<size_t>(j) * a + i] = W[static_cast<size_t>(i) * b + j];
}

// Split [0, n_rows) into parts with about the same number of pairs (dst rows weighted by use).
std::vector<int64_t> balancedRowSplit(const PairList& pairs, int64_t n_rows, int parts)
{
  std::vector<int64_t> bounds(static_cast<size_t>(parts) + 1, n_rows);
  bounds[0] = 0;
  if (parts == 1)
    return bounds;
  std::vector<int64_t> count(static_cast<size_t>(n_rows) + 1, 0);
  for (int32_t d : pairs.dst)
    ++count[static_cast<size_t>(d) + 1];
  for (int64_t i = 0; i < n_rows; ++i)
    count[static_cast<size_t>(i) + 1] += count[static_cast<size_t>(i)];
  const int64_t total = count[static_cast<size_t>(n_rows)];
  for (int t = 1; t < parts; ++t) {
    const int64_t target = total * t / parts;
    bounds[static_cast<size_t>(t)] = std::lower_bound(count.begin(), count.end(), target) - count.begin();
    bounds[static_cast<size_t>(t)] =
        std::min(n_rows, std::max(bounds[static_cast<size_t>(t) - 1], bounds[static_cast<size_t>(t)]));
  }
  return bounds;
}

void pointwiseForward(const FeatureMatrix& X, const float* W, int cin, int cout, FeatureMatrix& Y)
{
  const int64_t n = X.rows();
  const int64_t work = n * cin * cout;
  const int threads = work >= kParallelWork ? maxThreads() : 1;
  const float* xp = X.data();
  float* yp = Y.data();
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
#endif
  for (int t = 0; t < threads; ++t) {
    const int64_t r0 = n * t / threads, r1 = n * (t + 1) / threads;
    gatherGemmScatter(r1 - r0, nullptr, nullptr, xp + r0 * cin, cin, W, cin, cout, yp + r0 * cout, cout);
  }
}

// One weight-gradient task: pairs [p0, p1) of offset k (src/dst null = identity rows).
struct GradTask {
  int64_t k, p0, p1;
  int64_t partial; // index into partial buffers, -1 = accumulate directly into dW_k
};

void weightGradImpl(int64_t K, const int64_t* begin, const int32_t* src, const int32_t* dst, const FeatureMatrix& X,
                    const FeatureMatrix& G, float* dW)
{
  const int cx = static_cast<int>(X.cols()), cg = static_cast<int>(G.cols());
  const int64_t wsize = static_cast<int64_t>(cx) * cg;
  std::vector<GradTask> tasks;
  std::vector<int64_t> multi; // offsets split into several chunks
  int64_t n_partials = 0, total = 0;
  for (int64_t k = 0; k < K; ++k) {
    const int64_t b = begin[k], e = begin[k + 1];
    if (e <= b)
      continue;
    total += e - b;
    if (e - b <= kGradChunk) {
      tasks.push_back({k, b, e, -1});
    } else {
      multi.push_back(k);
      for (int64_t p = b; p < e; p += kGradChunk)
        tasks.push_back({k, p, std::min(e, p + kGradChunk), n_partials++});
    }
  }
  std::vector<float> partials(static_cast<size_t>(n_partials * wsize), 0.0f);
  [[maybe_unused]] const int threads = (total * wsize >= kParallelWork && tasks.size() > 1) ? maxThreads() : 1;
  const int64_t n_tasks = static_cast<int64_t>(tasks.size());
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1)
#endif
  for (int64_t t = 0; t < n_tasks; ++t) {
    const GradTask& task = tasks[static_cast<size_t>(t)];
    float* out = task.partial < 0 ? dW + task.k * wsize : partials.data() + task.partial * wsize;
    const int64_t n = task.p1 - task.p0;
    if (src) {
      weightGradAccumulate(n, src + task.p0, dst + task.p0, X.data(), cx, G.data(), cg, cx, cg, out);
    } else {
      weightGradAccumulate(n, nullptr, nullptr, X.data() + task.p0 * cx, cx, G.data() + task.p0 * cg, cg, cx, cg, out);
    }
  }
  // Chunks of one offset are added in chunk order.
  for (const GradTask& task : tasks) {
    if (task.partial < 0)
      continue;
    float* w = dW + task.k * wsize;
    const float* p = partials.data() + task.partial * wsize;
    for (int64_t i = 0; i < wsize; ++i)
      w[i] += p[i];
  }
}

void biasGrad(const FeatureMatrix& G, float* db)
{
  const int64_t n = G.rows();
  const int c = static_cast<int>(G.cols());
  std::vector<double> acc(static_cast<size_t>(c), 0.0);
  for (int64_t i = 0; i < n; ++i) {
    const float* g = G.data() + i * c;
    for (int j = 0; j < c; ++j)
      acc[static_cast<size_t>(j)] += g[j];
  }
  for (int j = 0; j < c; ++j)
    db[j] += static_cast<float>(acc[static_cast<size_t>(j)]);
}

void addBias(FeatureMatrix& Y, const float* b)
{
  const int64_t n = Y.rows();
  const int c = static_cast<int>(Y.cols());
  for (int64_t i = 0; i < n; ++i) {
    float* y = Y.data() + i * c;
    for (int j = 0; j < c; ++j)
      y[j] += b[j];
  }
}

} // namespace

void sparseConvolutionAccumulate(const PairList& pairs, const FeatureMatrix& X, const float* weights, int a, int b,
                                 bool transpose_weights, FeatureMatrix& Y)
{
  if (X.cols() != a || Y.cols() != b)
    throw std::invalid_argument("sparseConvolutionAccumulate: channel mismatch");
  const int64_t K = pairs.volume();
  const int64_t n_dst = Y.rows();
  const int64_t wsize = static_cast<int64_t>(a) * b;
  const int64_t work = pairs.size() * wsize;
  int threads = work >= kParallelWork ? maxThreads() : 1;
  threads = static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(threads, n_dst)));
  const std::vector<int64_t> bounds = balancedRowSplit(pairs, n_dst, threads);
#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
#endif
  for (int t = 0; t < threads; ++t) {
    const int64_t r0 = bounds[static_cast<size_t>(t)], r1 = bounds[static_cast<size_t>(t) + 1];
    if (r1 <= r0)
      continue;
    std::vector<float> wt;
    for (int64_t k = 0; k < K; ++k) {
      const int32_t* d0 = pairs.dst.data() + pairs.begin[static_cast<size_t>(k)];
      const int32_t* d1 = pairs.dst.data() + pairs.begin[static_cast<size_t>(k) + 1];
      if (d0 == d1)
        continue;
      const int32_t* lo = threads == 1 ? d0 : std::lower_bound(d0, d1, static_cast<int32_t>(r0));
      const int32_t* hi = threads == 1 ? d1 : std::lower_bound(lo, d1, static_cast<int32_t>(r1));
      if (hi == lo)
        continue;
      const int64_t off = lo - pairs.dst.data();
      const float* W = weights + k * wsize;
      if (transpose_weights) {
        transposeInto(W, b, a, wt); // stored b x a -> a x b
        W = wt.data();
      }
      gatherGemmScatter(hi - lo, pairs.src.data() + off, lo, X.data(), a, W, a, b, Y.data(), b);
    }
  }
}

void sparseConvolutionWeightGrad(const PairList& pairs, const FeatureMatrix& X, const FeatureMatrix& G, float* dW)
{
  weightGradImpl(pairs.volume(), pairs.begin.data(), pairs.src.data(), pairs.dst.data(), X, G, dW);
}

// ------------------------------------------------------------------------------------------------
namespace {
std::vector<int64_t> kernelShape(const ConvolutionSpec& s, bool pointwise)
{
  if (pointwise)
    return {s.in_channels, s.out_channels};
  return {kernelVolume(s.kernel_size, s.dimension), s.in_channels, s.out_channels};
}

ConvolutionSpec checkedSpec(const std::string& name, const ConvolutionSpec& s)
{
  if (s.dimension < 1 || s.dimension > kMaxDimension)
    throw std::invalid_argument("Convolution '" + name + "': dimension must be in 1..6");
  if (s.in_channels < 1 || s.out_channels < 1)
    throw std::invalid_argument("Convolution '" + name + "': channel counts must be >= 1");
  if (s.kernel_size < 1 || s.kernel_size % 2 == 0)
    throw std::invalid_argument("Convolution '" + name + "': kernel size must be odd");
  if (s.stride < 1 || (s.stride & (s.stride - 1)) != 0)
    throw std::invalid_argument("Convolution '" + name + "': stride must be a power of two");
  return s;
}
} // namespace

Convolution::Convolution(const std::string& name, const ConvolutionSpec& spec, bool allocate)
    : spec_(checkedSpec(name, spec)), pointwise_(spec.kernel_size == 1 && spec.stride == 1 && !spec.transposed),
      volume_(kernelVolume(spec.kernel_size, spec.dimension)),
      weight_(name + ".kernel", kernelShape(spec, pointwise_), true, allocate),
      bias_(name + ".bias", spec.bias ? std::vector<int64_t>{1, spec.out_channels} : std::vector<int64_t>{0}, true,
            allocate)
{}

void Convolution::collectParameters(std::vector<Parameter*>& out)
{
  out.push_back(&weight_);
  if (spec_.bias)
    out.push_back(&bias_);
}

void Convolution::appendKernelMapRequest(int input_stride, std::vector<KernelMapRequest>& out) const
{
  if (pointwise_)
    return;
  if (!spec_.transposed)
    out.push_back({input_stride, input_stride * spec_.stride, spec_.kernel_size, false});
  else if (input_stride % spec_.stride == 0)
    out.push_back({input_stride / spec_.stride, input_stride, spec_.kernel_size, true});
}

SparseTensor Convolution::forward(const SparseTensor& input, ConvolutionCache* cache) const
{
  if (input.isNull())
    throw std::invalid_argument("Convolution '" + weight_.name() + "': null input tensor");
  if (input.dimension() != spec_.dimension)
    throw std::invalid_argument("Convolution '" + weight_.name() + "': input dimension " +
                                std::to_string(input.dimension()) + ", layer dimension " +
                                std::to_string(spec_.dimension));
  if (input.channels() != spec_.in_channels)
    throw std::invalid_argument("Convolution '" + weight_.name() + "': input has " + std::to_string(input.channels()) +
                                " channels, layer expects " + std::to_string(spec_.in_channels));
  if (!weight_.data())
    throw std::logic_error("Convolution '" + weight_.name() + "': weights not allocated");
  const int cin = spec_.in_channels, cout = spec_.out_channels;
  const FeatureMatrix& X = input.features();
  CoordinateManager& mgr = *input.manager();
  const int s_in = input.tensorStride();
  int s_out = s_in;
  FeatureMatrix Y;
  if (pointwise_) {
    Y = FeatureMatrix::Zero(X.rows(), cout);
    pointwiseForward(X, weight_.data(), cin, cout, Y);
  } else if (!spec_.transposed) {
    s_out = s_in * spec_.stride;
    if (spec_.stride != 1)
      mgr.stridedCoordinates(s_in, s_out);
    const KernelMap& map = mgr.kernelMap(s_in, s_out, spec_.kernel_size);
    Y = FeatureMatrix::Zero(map.numOutputs(), cout);
    sparseConvolutionAccumulate(map.byOutput(), X, weight_.data(), cin, cout, false, Y);
  } else {
    if (s_in % spec_.stride != 0)
      throw std::invalid_argument("Convolution '" + weight_.name() + "': transposed stride " +
                                  std::to_string(spec_.stride) + " does not divide tensor stride " +
                                  std::to_string(s_in));
    s_out = s_in / spec_.stride;
    if (!mgr.hasStride(s_out))
      throw std::invalid_argument("Convolution '" + weight_.name() +
                                  "': transposed convolution needs the "
                                  "coordinate set at tensor stride " +
                                  std::to_string(s_out) + " (it reuses the encoder's coordinates)");
    // ME: the transposed map is the strided map from the fine set to the coarse set, swapped.
    const KernelMap& map = mgr.kernelMap(s_out, s_in, spec_.kernel_size);
    Y = FeatureMatrix::Zero(map.numInputs(), cout);
    sparseConvolutionAccumulate(map.byInput(), X, weight_.data(), cin, cout, false, Y);
  }
  if (spec_.bias)
    addBias(Y, bias_.data());
  if (cache)
    cache->input = input;
  return SparseTensor(input.manager(), s_out, std::move(Y));
}

FeatureMatrix Convolution::backward(const FeatureMatrix& grad_output, const ConvolutionCache& cache)
{
  const SparseTensor& input = cache.input;
  if (input.isNull())
    throw std::logic_error("Convolution '" + weight_.name() + "': backward without a recorded forward");
  const int cin = spec_.in_channels, cout = spec_.out_channels;
  if (grad_output.cols() != cout)
    throw std::invalid_argument("Convolution '" + weight_.name() + "': gradient has wrong channel count");
  const FeatureMatrix& X = input.features();
  CoordinateManager& mgr = *input.manager();
  const int s_in = input.tensorStride();
  FeatureMatrix dX = FeatureMatrix::Zero(X.rows(), cin);
  if (pointwise_) {
    if (grad_output.rows() != X.rows())
      throw std::invalid_argument("Convolution '" + weight_.name() + "': gradient has wrong row count");
    const int64_t begin[2] = {0, X.rows()};
    weightGradImpl(1, begin, nullptr, nullptr, X, grad_output, weight_.grad());
    std::vector<float> wt;
    transposeInto(weight_.cdata(), cin, cout, wt);
    pointwiseForward(grad_output, wt.data(), cout, cin, dX);
  } else {
    const KernelMap& map = spec_.transposed ? mgr.kernelMap(s_in / spec_.stride, s_in, spec_.kernel_size)
                                            : mgr.kernelMap(s_in, s_in * spec_.stride, spec_.kernel_size);
    const PairList& fwd = spec_.transposed ? map.byInput() : map.byOutput();
    const PairList& bwd = spec_.transposed ? map.byOutput() : map.byInput();
    const int64_t n_out = spec_.transposed ? map.numInputs() : map.numOutputs();
    if (grad_output.rows() != n_out)
      throw std::invalid_argument("Convolution '" + weight_.name() + "': gradient has wrong row count");
    sparseConvolutionWeightGrad(fwd, X, grad_output, weight_.grad());
    sparseConvolutionAccumulate(bwd, grad_output, weight_.cdata(), cout, cin, true, dX);
  }
  if (spec_.bias)
    biasGrad(grad_output, bias_.grad());
  return dX;
}

} // namespace sparse
} // namespace pcl_dgr
