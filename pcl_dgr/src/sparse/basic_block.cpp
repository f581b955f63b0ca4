#include <pcl_dgr/sparse/activation.h>
#include <pcl_dgr/sparse/basic_block.h>

namespace pcl_dgr {
namespace sparse {

namespace {
ConvolutionSpec blockConv(int dimension, int channels, int kernel_size)
{
  ConvolutionSpec s;
  s.dimension = dimension;
  s.in_channels = channels;
  s.out_channels = channels;
  s.kernel_size = kernel_size;
  s.stride = 1;
  return s;
}
} // namespace

BasicBlock::BasicBlock(const std::string& name, int dimension, int channels, int kernel_size, float bn_eps,
                       float bn_momentum, bool allocate)
    : conv1(name + ".conv1", blockConv(dimension, channels, kernel_size), allocate),
      norm1(name + ".norm1", channels, bn_eps, bn_momentum, allocate),
      conv2(name + ".conv2", blockConv(dimension, channels, kernel_size), allocate),
      norm2(name + ".norm2", channels, bn_eps, bn_momentum, allocate)
{}

void BasicBlock::collectParameters(std::vector<Parameter*>& out)
{
  conv1.collectParameters(out);
  norm1.collectParameters(out);
  conv2.collectParameters(out);
  norm2.collectParameters(out);
}

void BasicBlock::appendKernelMapRequests(int stride, std::vector<KernelMapRequest>& out) const
{
  conv1.appendKernelMapRequest(stride, out);
  conv2.appendKernelMapRequest(stride, out);
}

SparseTensor BasicBlock::forward(const SparseTensor& x, bool training, BasicBlockCache* cache)
{
  SparseTensor h = conv1.forward(x, cache ? &cache->conv1 : nullptr);
  h = relu(norm1.forward(h, training, cache ? &cache->norm1 : nullptr));
  h = conv2.forward(h, cache ? &cache->conv2 : nullptr);
  h = norm2.forward(h, training, cache ? &cache->norm2 : nullptr);
  FeatureMatrix out = (h.features() + x.features()).cwiseMax(0.0f);
  if (cache)
    cache->output = out;
  return x.withFeatures(std::move(out));
}

SparseTensor BasicBlock::forwardEval(const SparseTensor& x) const
{
  SparseTensor h = norm1.forwardEval(conv1.forward(x), nullptr, true);
  h = norm2.forwardEval(conv2.forward(h));
  return x.withFeatures((h.features() + x.features()).cwiseMax(0.0f));
}

FeatureMatrix BasicBlock::backward(const FeatureMatrix& grad_output, const BasicBlockCache& cache)
{
  const FeatureMatrix g = reluBackward(grad_output, cache.output);
  FeatureMatrix h = norm2.backward(g, cache.norm2);
  h = conv2.backward(h, cache.conv2);
  // conv2's input is the ReLU output of the first half.
  h = reluBackward(h, cache.conv2.input.features());
  h = norm1.backward(h, cache.norm1);
  h = conv1.backward(h, cache.conv1);
  return h + g;
}

} // namespace sparse
} // namespace pcl_dgr
