// ResUNet: presets, wiring against the reference layer order, row alignment, determinism,
// thread safety, error handling and a short training run.
#include "sparse_test_utils.h"

#include <pcl_dgr/sparse/activation.h>
#include <pcl_dgr/sparse/gemm.h>
#include <pcl_dgr/sparse/optimizer.h>
#include <pcl_dgr/sparse/resunet.h>

#include <array>
#include <map>
#include <set>
#include <thread>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl_dgr::sparse;
using namespace sparse_test;

namespace {
ResUNetConfig tinyConfig(int D)
{
  ResUNetConfig c;
  c.dimension = D;
  c.in_channels = 1;
  c.out_channels = 2;
  c.conv1_kernel = 3;
  c.encoder_channels = {4, 6, 8};
  c.decoder_channels = {5, 4, 6};
  c.block_kernels = {3, 3, 3};
  c.down_kernels = {3, 3};
  return c;
}

void perturbBatchNorm(ResUNet& net, uint64_t seed)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (Parameter* p : net.stateTensors()) {
    const std::string& n = p->name();
    if (n.find(".bn.") == std::string::npos && n != "final.bias")
      continue;
    for (int64_t i = 0; i < p->numel(); ++i)
      p->data()[i] += n.find("running_var") != std::string::npos ? std::abs(u(rng)) : u(rng);
  }
}

int64_t numelOf(const ResUNet& net, const std::string& prefix)
{
  int64_t s = 0;
  for (const Parameter* p : net.stateTensors())
    if (p->name().compare(0, prefix.size(), prefix) == 0 && p->name().find(".kernel") != std::string::npos)
      s += p->numel();
  return s;
}
} // namespace

TEST_CASE("exact ResUNetBN2C preset has the reference's parameter counts and state-dict names", "[sparse][resunet]")
{
  const ResUNetConfig inlier = ResUNetConfig::exactResUNetBN2C(6, 1, 1, 3);
  CHECK(inlier.parameterCount() == 235926689);
  CHECK(ResUNetConfig::exactResUNetBN2C(6, 1, 1, 5).parameterCount() == 236403361);
  CHECK(ResUNetConfig::exactResUNetBN2C(3, 1, 32, 7).parameterCount() == 8760384);
  CHECK(ResUNetConfig::exactResUNetBN2C(3, 1, 32, 5).parameterCount() == 8753408);
  CHECK(ResUNetConfig::exactResUNetBN2C(3, 1, 32, 7).normalize_output);
  CHECK_FALSE(inlier.normalize_output);

  const ResUNet net(inlier, /*allocate=*/false); // shapes only, no 0.9 GB allocation
  CHECK(net.parameterCount() == 235926689);
  std::map<std::string, std::vector<int64_t>> shapes;
  for (const Parameter* p : net.stateTensors())
    shapes[p->name()] = p->shape();
  CHECK(shapes.at("conv1.kernel") == std::vector<int64_t>{729, 1, 32});
  CHECK(shapes.at("norm1.bn.running_var") == std::vector<int64_t>{32});
  CHECK(shapes.at("block1.conv1.kernel") == std::vector<int64_t>{729, 32, 32});
  CHECK(shapes.at("block1.norm2.bn.weight") == std::vector<int64_t>{32});
  CHECK(shapes.at("conv4_tr.kernel") == std::vector<int64_t>{729, 256, 128});
  CHECK(shapes.at("conv3_tr.kernel") == std::vector<int64_t>{729, 256, 64});
  CHECK(shapes.at("conv2_tr.kernel") == std::vector<int64_t>{729, 128, 64});
  CHECK(shapes.at("conv1_tr.kernel") == std::vector<int64_t>{96, 64});
  CHECK(shapes.at("final.kernel") == std::vector<int64_t>{64, 1});
  CHECK(shapes.at("final.bias") == std::vector<int64_t>{1, 1});
  CHECK(shapes.count("block4_tr.norm1.bn.running_mean") == 1);
  // Per-layer counts of dgr-reference.md section 2.3.
  CHECK(numelOf(net, "conv1.") == 23328);
  CHECK(numelOf(net, "block1.") == 1492992);
  CHECK(numelOf(net, "conv2.") == 1492992);
  CHECK(numelOf(net, "block2.") == 5971968);
  CHECK(numelOf(net, "conv3.") == 5971968);
  CHECK(numelOf(net, "block3.") == 23887872);
  CHECK(numelOf(net, "conv4.") == 23887872);
  CHECK(numelOf(net, "block4.") == 95551488);
  CHECK(numelOf(net, "conv4_tr.") == 23887872);
  CHECK(numelOf(net, "block4_tr.") == 23887872);
  CHECK(numelOf(net, "conv3_tr.") == 11943936);
  CHECK(numelOf(net, "block3_tr.") == 5971968);
  CHECK(numelOf(net, "conv2_tr.") == 5971968);
  CHECK(numelOf(net, "block2_tr.") == 5971968);
  CHECK(numelOf(net, "conv1_tr.") == 6144);
}

TEST_CASE("compact preset and configuration text round trip", "[sparse][resunet]")
{
  const ResUNetConfig c = ResUNetConfig::compact(6, 1, 1, 3);
  CHECK(c.levels() == 4);
  CHECK(ResUNet(c, false).parameterCount() == c.parameterCount());
  const ResUNetConfig back = ResUNetConfig::fromString(c.toString());
  CHECK(back == c);
  CHECK(ResUNetConfig::fromString(ResUNetConfig::exactResUNetBN2C(3, 1, 32, 7).toString()) ==
        ResUNetConfig::exactResUNetBN2C(3, 1, 32, 7));
  CHECK_THROWS_AS(ResUNetConfig::fromString("name=x;D=6"), std::invalid_argument);
  ResUNetConfig bad = c;
  bad.block_kernels = {3, 3};
  CHECK_THROWS_AS(bad.validate(), std::invalid_argument);
  bad = c;
  bad.dimension = 7;
  CHECK_THROWS_AS(bad.validate(), std::invalid_argument);
  bad = c;
  bad.encoder_channels = {16};
  bad.decoder_channels = {16};
  bad.block_kernels = {3};
  bad.down_kernels = {};
  CHECK_THROWS_AS(ResUNet(bad), std::invalid_argument);
}

TEST_CASE("ResUNet follows the reference layer order (hand-wired composition)", "[sparse][resunet]")
{
  const ResUNetConfig cfg = tinyConfig(3);
  ResUNet net(cfg);
  net.initialize(3);
  perturbBatchNorm(net, 4);
  const int n = 80;
  const SparseTensor x = SparseTensor::fromCoordinates(3, randomUniqueCoords(3, n, 4, 5), randomFeatures(n, 1, 6));

  // Separate layers with the same names, weights copied by name.
  auto copy = [&](std::vector<Parameter*> ps) {
    for (Parameter* p : ps) {
      const Parameter* src = net.findTensor(p->name());
      REQUIRE(src);
      std::copy(src->data(), src->data() + p->numel(), p->data());
    }
  };
  auto conv = [&](const std::string& name, int cin, int cout, int k, int stride, bool tr, bool bias = false) {
    ConvolutionSpec s;
    s.dimension = 3;
    s.in_channels = cin;
    s.out_channels = cout;
    s.kernel_size = k;
    s.stride = stride;
    s.transposed = tr;
    s.bias = bias;
    auto c = std::make_unique<Convolution>(name, s);
    std::vector<Parameter*> ps;
    c->collectParameters(ps);
    copy(ps);
    return c;
  };
  auto norm = [&](const std::string& name, int c) {
    auto b = std::make_unique<BatchNorm>(name, c);
    std::vector<Parameter*> ps;
    b->collectParameters(ps);
    copy(ps);
    return b;
  };
  auto block = [&](const std::string& name, int c) {
    auto b = std::make_unique<BasicBlock>(name, 3, c, 3, 1e-5f, 0.05f);
    std::vector<Parameter*> ps;
    b->collectParameters(ps);
    copy(ps);
    return b;
  };
  // Encoder: conv -> BN -> block (no ReLU between BN and block; the block ends with ReLU).
  SparseTensor s1 =
      block("block1", 4)->forwardEval(norm("norm1", 4)->forwardEval(conv("conv1", 1, 4, 3, 1, false)->forward(x)));
  SparseTensor s2 =
      block("block2", 6)->forwardEval(norm("norm2", 6)->forwardEval(conv("conv2", 4, 6, 3, 2, false)->forward(s1)));
  SparseTensor s4 =
      block("block3", 8)->forwardEval(norm("norm3", 8)->forwardEval(conv("conv3", 6, 8, 3, 2, false)->forward(s2)));
  // Decoder: transposed conv -> BN -> block, then cat(decoder, skip).
  SparseTensor d = block("block3_tr", 6)
                       ->forwardEval(norm("norm3_tr", 6)->forwardEval(conv("conv3_tr", 8, 6, 3, 2, true)->forward(s4)));
  d = concatenate(d, s2);
  d = block("block2_tr", 4)
          ->forwardEval(norm("norm2_tr", 4)->forwardEval(conv("conv2_tr", 12, 4, 3, 2, true)->forward(d)));
  d = concatenate(d, s1);
  d = relu(conv("conv1_tr", 8, 5, 1, 1, false)->forward(d));
  const SparseTensor manual = conv("final", 5, 2, 1, 1, false, true)->forward(d);

  const SparseTensor y = net.infer(x);
  CHECK(y.features() == manual.features());
  CHECK(net.forward(x, false).features() == manual.features());
  CHECK(&y.coordinates() == &x.coordinates());
}

TEST_CASE("outputs follow input rows (permutation equivariance, bitwise)", "[sparse][resunet]")
{
  const ResUNetConfig cfg = tinyConfig(6);
  ResUNet net(cfg);
  net.initialize(9);
  perturbBatchNorm(net, 10);
  const int n = 300;
  const std::vector<int32_t> c = randomUniqueCoords(6, n, 3, 11);
  const FeatureMatrix f = randomFeatures(n, 1, 12);
  std::vector<int> perm(n);
  for (int i = 0; i < n; ++i)
    perm[static_cast<size_t>(i)] = (i * 7919 + 13) % n;
  std::vector<int32_t> pc(c.size());
  FeatureMatrix pf(n, 1);
  for (int i = 0; i < n; ++i) {
    std::copy(c.begin() + perm[static_cast<size_t>(i)] * 6, c.begin() + perm[static_cast<size_t>(i)] * 6 + 6,
              pc.begin() + i * 6);
    pf(i, 0) = f(perm[static_cast<size_t>(i)], 0);
  }
  const FeatureMatrix y = net.infer(SparseTensor::fromCoordinates(6, c, f)).features();
  const FeatureMatrix py = net.infer(SparseTensor::fromCoordinates(6, pc, pf)).features();
  for (int i = 0; i < n; ++i)
    CHECK(py.row(i) == y.row(perm[static_cast<size_t>(i)]));
}

TEST_CASE("results do not depend on the number of threads; concurrent inference is safe", "[sparse][resunet]")
{
  const ResUNetConfig cfg = ResUNetConfig::compact(6, 1, 1, 3);
  ResUNet net(cfg);
  net.initialize(21);
  const int n = 3000;
  const std::vector<int32_t> c = randomUniqueCoords(6, n, 12, 22);
  const SparseTensor x = SparseTensor::withOnes(6, c);
  const FeatureMatrix g = randomFeatures(n, 1, 23, 1e-3f);
  FeatureMatrix ref_y;
  std::vector<std::vector<float>> ref_grad;
  for (int threads : {1, 2, 3}) {
#ifdef _OPENMP
    omp_set_num_threads(threads);
#endif
    const FeatureMatrix y = net.infer(SparseTensor::withOnes(6, c)).features();
    net.zeroGrad();
    ResUNet copy(cfg);
    copy.initialize(21);
    copy.forward(SparseTensor::withOnes(6, c), true);
    copy.backward(g);
    std::vector<std::vector<float>> grads;
    for (Parameter* p : copy.parameters())
      grads.push_back(p->gradBuffer());
    if (threads == 1) {
      ref_y = y;
      ref_grad = grads;
    } else {
      CHECK(y == ref_y);
      CHECK(grads == ref_grad);
    }
  }
#ifdef _OPENMP
  omp_set_num_threads(2);
#endif
  std::vector<FeatureMatrix> outs(4);
  std::vector<std::thread> pool;
  for (int t = 0; t < 4; ++t)
    pool.emplace_back([&, t]() { outs[static_cast<size_t>(t)] = net.infer(SparseTensor::withOnes(6, c)).features(); });
  for (auto& th : pool)
    th.join();
  for (const auto& o : outs)
    CHECK(o == ref_y);
  (void)x;
}

TEST_CASE("generic, AVX2 and AVX-512 kernels agree (forward and gradients)", "[sparse][resunet]")
{
  ResUNetConfig cfg = tinyConfig(6);
  cfg.encoder_channels = {5, 19, 40}; // column counts that exercise every tail path
  cfg.decoder_channels = {7, 17, 33};
  const std::vector<int32_t> c = randomUniqueCoords(6, 500, 3, 32);
  const FeatureMatrix g = randomFeatures(500, 2, 33);
  const KernelIsa saved = kernelIsa();
  FeatureMatrix ref;
  std::vector<std::vector<float>> ref_grad;
  for (KernelIsa isa : {KernelIsa::Generic, KernelIsa::Avx2Fma, KernelIsa::Avx512}) {
    if (!kernelIsaSupported(isa))
      continue;
    setKernelIsa(isa);
    INFO(kernelIsaName());
    ResUNet net(cfg);
    net.initialize(31);
    const FeatureMatrix y = net.forward(SparseTensor::withOnes(6, c), true).features();
    net.backward(g);
    std::vector<std::vector<float>> grads;
    for (Parameter* p : net.parameters())
      grads.push_back(p->gradBuffer());
    if (isa == KernelIsa::Generic) {
      ref = y;
      ref_grad = grads;
      continue;
    }
    CHECK((y - ref).cwiseAbs().maxCoeff() <= 1e-4f * std::max(1.0f, ref.cwiseAbs().maxCoeff()));
    for (size_t i = 0; i < grads.size(); ++i) {
      float worst = 0, scale = 1;
      for (size_t j = 0; j < grads[i].size(); ++j) {
        worst = std::max(worst, std::abs(grads[i][j] - ref_grad[i][j]));
        scale = std::max(scale, std::abs(ref_grad[i][j]));
      }
      CHECK(worst <= 1e-3f * scale);
    }
  }
  setKernelIsa(saved);
}

TEST_CASE("ResUNet input validation and empty inputs", "[sparse][resunet]")
{
  ResUNet net(tinyConfig(6));
  net.initialize(1);
  const SparseTensor empty = SparseTensor::fromCoordinates(6, {}, FeatureMatrix(0, 1));
  CHECK(net.infer(empty).size() == 0);
  CHECK(net.forward(empty, false).size() == 0);
  CHECK_THROWS_AS(net.forward(empty, true), std::invalid_argument);
  CHECK_THROWS_AS(net.infer(SparseTensor::withOnes(6, {0, 0, 0, 0, 0, 0}, 2)), std::invalid_argument);
  CHECK_THROWS_AS(net.infer(SparseTensor::withOnes(3, {0, 0, 0})), std::invalid_argument);
  CHECK_THROWS_AS(net.infer(SparseTensor()), std::invalid_argument);
  ResUNet fresh(tinyConfig(6));
  CHECK_THROWS_AS(fresh.backward(FeatureMatrix::Zero(1, 2)), std::logic_error);
  const SparseTensor one = SparseTensor::withOnes(6, {1, 2, 3, 4, 5, 6});
  CHECK(net.forward(one, true).size() == 1); // a single point trains (BN variance 0)
  CHECK_THROWS_AS(net.backward(FeatureMatrix::Zero(2, 2)), std::invalid_argument);
  CHECK_NOTHROW(net.backward(FeatureMatrix::Zero(1, 2)));
}

namespace {
// Inliers (x, x + t) on a plane in 6-D, outliers random: a toy inlier-classification problem.
void toyProblem(int n, uint64_t seed, std::vector<int32_t>& coords, FeatureMatrix& labels)
{
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> u(-12, 12);
  std::bernoulli_distribution inl(0.4);
  std::set<std::array<int32_t, 3>> used;
  coords.clear();
  labels.resize(n, 1);
  for (int i = 0; i < n;) {
    std::array<int32_t, 3> s = {u(rng), u(rng), 0};
    if (!used.insert(s).second)
      continue;
    const bool is_in = inl(rng);
    const int32_t row[6] = {s[0], s[1], s[2], is_in ? s[0] + 3 : u(rng), is_in ? s[1] - 2 : u(rng), is_in ? 5 : u(rng)};
    coords.insert(coords.end(), row, row + 6);
    labels(i++, 0) = is_in ? 1.0f : 0.0f;
  }
}

double bceStep(ResUNet& net, Optimizer& opt, const std::vector<int32_t>& coords, const FeatureMatrix& labels)
{
  const SparseTensor y = net.forward(SparseTensor::withOnes(6, coords), true);
  const FeatureMatrix p = sigmoid(y.features());
  const int64_t n = labels.rows();
  double loss = 0;
  FeatureMatrix g(n, 1);
  for (int64_t i = 0; i < n; ++i) {
    const double pi = std::min(std::max(static_cast<double>(p(i, 0)), 1e-7), 1 - 1e-7);
    loss -= labels(i, 0) * std::log(pi) + (1 - labels(i, 0)) * std::log(1 - pi);
    g(i, 0) = static_cast<float>((p(i, 0) - labels(i, 0)) / n);
  }
  net.zeroGrad();
  net.backward(g);
  opt.step();
  return loss / static_cast<double>(n);
}
} // namespace

TEST_CASE("a small network learns a toy inlier problem with SGD and with Adam", "[sparse][resunet]")
{
  std::vector<int32_t> coords;
  FeatureMatrix labels;
  toyProblem(300, 5, coords, labels);
  ResUNetConfig cfg = tinyConfig(6);
  cfg.out_channels = 1;
  for (int which = 0; which < 2; ++which) {
    ResUNet net(cfg);
    net.initialize(77);
    std::unique_ptr<Optimizer> opt;
    if (which == 0)
      opt = std::make_unique<SGD>(net.parameters(), 0.1, 0.8, 1e-4);
    else
      opt = std::make_unique<Adam>(net.parameters(), 0.01);
    const double first = bceStep(net, *opt, coords, labels);
    double last = first;
    for (int it = 0; it < 40; ++it)
      last = bceStep(net, *opt, coords, labels);
    INFO((which == 0 ? "SGD" : "Adam") << ": BCE " << first << " -> " << last);
    CHECK(last < 0.6 * first);
  }
}
