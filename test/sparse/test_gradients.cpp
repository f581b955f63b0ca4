// Backward of every layer against central finite differences.
//
// Tolerances: the engine computes in float32 while losses are summed in double. For a loss L of
// magnitude ~10, float rounding perturbs L by ~1e-5, which a central difference with step h turns
// into an error of ~1e-5 / (2 h). Convolutions are linear in inputs and weights, so a large step
// (h = 0.25) has no truncation error and 1e-4 relative agreement is expected; nonlinear layers
// (BN, ReLU, sigmoid, normalisation, whole networks) use h = 1e-2 .. 2e-3, where rounding (<= 3e-3)
// and truncation (O(h^2)) both stay below the 1e-2 tolerance. Errors are relative to max(1, |g|).
//
// ReLU kinks: a central difference across a kink measures the average of two slopes. With BN in
// training mode one perturbed value shifts the statistics of a whole channel, so many units move
// and crossings are frequent. Blocks and networks are therefore checked twice: with BN biases
// shifted so that no ReLU input is near 0 (every parameter, 98-100 % of samples within tolerance),
// and with active ReLUs, where a gradient bug shows as a wrong median per tensor while rare kink
// crossings are tolerated (at least 90 % of all samples within tolerance; BN affine parameters,
// which move a whole channel, only in the kink-free run).
#include "sparse_test_utils.h"

#include <pcl_dgr/sparse/activation.h>
#include <pcl_dgr/sparse/basic_block.h>
#include <pcl_dgr/sparse/resunet.h>

#include <sstream>

using namespace pcl_dgr::sparse;
using namespace sparse_test;

namespace {


void randomize(Parameter& p, uint64_t seed, float scale = 0.5f)
{
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-scale, scale);
  for (int64_t i = 0; i < p.numel(); ++i)
    p.data()[i] = u(rng);
}

// Relative errors of analytic[i] against the central difference of loss() w.r.t. x[i] on up to
// `samples` indices (all when fewer).
std::vector<double> gradientErrors(float* x, const float* analytic, int64_t n, const std::function<double()>& loss,
                                   float h, int samples, uint64_t seed, std::string* worst_text = nullptr)
{
  std::vector<int64_t> idx;
  if (n <= samples) {
    for (int64_t i = 0; i < n; ++i)
      idx.push_back(i);
  } else {
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<int64_t> u(0, n - 1);
    for (int s = 0; s < samples; ++s)
      idx.push_back(u(rng));
  }
  std::vector<double> errs;
  double worst = -1;
  for (int64_t i : idx) {
    const double fd = centralDifference(x + i, h, loss);
    errs.push_back(relErr(fd, analytic[i]));
    if (worst_text && errs.back() > worst) {
      worst = errs.back();
      std::ostringstream o;
      o << "worst relative error " << worst << " at " << i << " (analytic " << analytic[i] << ", fd " << fd << ")";
      *worst_text = o.str();
    }
  }
  return errs;
}

// Every sample within tol.
void checkGradient(const std::string& what, float* x, const float* analytic, int64_t n,
                   const std::function<double()>& loss, float h, double tol, int samples = 24, uint64_t seed = 1)
{
  std::string text;
  const std::vector<double> e = gradientErrors(x, analytic, n, loss, h, samples, seed, &text);
  INFO(what << ": " << text);
  CHECK(*std::max_element(e.begin(), e.end()) <= tol);
}

double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Pools samples over several tensors: per-tensor median within tol, and at least `fraction` of all
// samples within tol (kink crossings are rare events, gradient bugs are not).
struct PooledCheck {
  double tol, fraction;
  size_t total = 0, good = 0;
  void add(const std::string& what, const std::vector<double>& e)
  {
    INFO(what << ": median relative error " << median(e));
    CHECK(median(e) <= tol);
    total += e.size();
    good += static_cast<size_t>(std::count_if(e.begin(), e.end(), [&](double v) { return v <= tol; }));
  }
  void finish()
  {
    INFO(good << " of " << total << " samples within " << tol);
    CHECK(static_cast<double>(good) >= fraction * static_cast<double>(total));
  }
};

struct ConvCase {
  const char* name;
  int stride;
  bool transposed;
  int k;
  bool bias;
};

} // namespace

TEST_CASE("convolution backward matches finite differences", "[sparse][gradients]")
{
  const int D = 3, n = 60;
  const std::vector<int32_t> coords = randomUniqueCoords(D, n, 3, 21);
  for (const ConvCase& cc : {ConvCase{"stride 1", 1, false, 3, false}, ConvCase{"stride 2", 2, false, 3, false},
                             ConvCase{"transposed", 2, true, 3, false}, ConvCase{"1x1 + bias", 1, false, 1, true},
                             ConvCase{"k5 stride 1", 1, false, 5, true}}) {
    SECTION(cc.name)
    {
      SparseTensor x = SparseTensor::fromCoordinates(D, coords, randomFeatures(n, 3, 4));
      if (cc.transposed) {
        // Input at stride 2 on the strided set of the fine coordinates.
        Convolution down("down", spec(D, 3, 3, 3, 2));
        x = down.forward(x);
        x = x.withFeatures(randomFeatures(x.size(), 3, 5));
      }
      Convolution conv("conv", spec(D, 3, 4, cc.k, cc.stride, cc.transposed, cc.bias));
      randomize(conv.weight(), 7);
      if (cc.bias)
        randomize(conv.bias(), 8);
      FeatureMatrix X = x.features();
      auto loss_r = std::make_shared<FeatureMatrix>();
      ConvolutionCache cache;
      const SparseTensor y0 = conv.forward(x, &cache);
      *loss_r = randomFeatures(y0.size(), 4, 9);
      const FeatureMatrix dX = conv.backward(*loss_r, cache);
      auto loss = [&]() { return dotLoss(conv.forward(x.withFeatures(X)).features(), *loss_r); };
      checkGradient(std::string(cc.name) + " dX", X.data(), dX.data(), X.size(), loss, 0.25f, 1e-4, 200);
      checkGradient(std::string(cc.name) + " dW", conv.weight().data(), conv.weight().grad(), conv.weight().numel(),
                    loss, 0.25f, 1e-4, 200);
      if (cc.bias)
        checkGradient(std::string(cc.name) + " db", conv.bias().data(), conv.bias().grad(), conv.bias().numel(), loss,
                      0.25f, 1e-4);
    }
  }
}

TEST_CASE("weight gradients split into fixed chunks match a double-precision reference", "[sparse][gradients]")
{
  // More pairs than one gradient task holds (4096): chunk partial sums are combined in order.
  const int n = 9000;
  const SparseTensor x = SparseTensor::fromCoordinates(2, randomUniqueCoords(2, n, 80, 3), randomFeatures(n, 5, 1));
  Convolution conv("c", spec(2, 5, 6, 1, 1));
  randomize(conv.weight(), 2);
  ConvolutionCache cache;
  conv.forward(x, &cache);
  const FeatureMatrix g = randomFeatures(n, 6, 3);
  conv.backward(g, cache);
  const Eigen::MatrixXd ref = x.features().cast<double>().transpose() * g.cast<double>();
  double worst = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 6; ++j)
      worst = std::max(worst, relErr(ref(i, j), conv.weight().grad()[i * 6 + j]));
  // float sums of ~4096 terms of size ~0.3: expected error ~1e-4 relative to sums of size ~30
  CHECK(worst < 1e-3);
}

TEST_CASE("batch normalisation backward (train and eval) matches finite differences", "[sparse][gradients]")
{
  const int n = 50, C = 4;
  const SparseTensor x0 =
      SparseTensor::fromCoordinates(2, randomUniqueCoords(2, n, 20, 2), randomFeatures(n, C, 3, 2.0f));
  for (bool training : {true, false}) {
    INFO("training " << training);
    BatchNorm bn("norm", C);
    randomize(bn.weight, 4, 1.5f);
    randomize(bn.bias, 5);
    randomize(bn.running_mean, 6);
    for (int c = 0; c < C; ++c)
      bn.running_var.data()[c] = 0.5f + 0.3f * c;
    FeatureMatrix X = x0.features();
    BatchNormCache cache;
    const SparseTensor y = bn.forward(x0, training, &cache);
    const FeatureMatrix R = randomFeatures(n, C, 7);
    const FeatureMatrix dX = bn.backward(R, cache);
    // Running statistics do not influence a training-mode output, so re-running forward is harmless.
    auto loss = [&]() { return dotLoss(bn.forward(x0.withFeatures(X), training).features(), R); };
    checkGradient("BN dX", X.data(), dX.data(), X.size(), loss, 1e-2f, 1e-2, 200);
    checkGradient("BN dgamma", bn.weight.data(), bn.weight.grad(), C, loss, 1e-2f, 1e-2);
    checkGradient("BN dbeta", bn.bias.data(), bn.bias.grad(), C, loss, 1e-2f, 1e-2);
  }
}

TEST_CASE("batch normalisation statistics follow PyTorch (biased normalisation, unbiased running var)",
          "[sparse][gradients]")
{
  FeatureMatrix f(4, 1);
  f << 1, 2, 3, 6;
  const SparseTensor x = SparseTensor::fromCoordinates(1, {0, 1, 2, 3}, f);
  BatchNorm bn("n", 1, 1e-5f, 0.05f);
  const SparseTensor y = bn.forward(x, true);
  // mean 3, biased var 3.5, unbiased var 14/3
  CHECK(y.features()(0, 0) == Approx((1 - 3) / std::sqrt(3.5 + 1e-5)).epsilon(1e-6));
  CHECK(bn.running_mean.data()[0] == Approx(0.05 * 3).epsilon(1e-6));
  CHECK(bn.running_var.data()[0] == Approx(0.95 + 0.05 * 14.0 / 3.0).epsilon(1e-6));
  const SparseTensor e = bn.forwardEval(x);
  CHECK(e.features()(0, 0) ==
        Approx((1 - bn.running_mean.data()[0]) / std::sqrt(bn.running_var.data()[0] + 1e-5)).epsilon(1e-6));
  CHECK_THROWS_AS(bn.forward(SparseTensor::fromCoordinates(1, {}, FeatureMatrix(0, 1)), true), std::invalid_argument);
}

TEST_CASE("pointwise operations: ReLU, sigmoid, row normalisation", "[sparse][gradients]")
{
  FeatureMatrix X = randomFeatures(20, 5, 11, 3.0f);
  const FeatureMatrix R = randomFeatures(20, 5, 12);
  const SparseTensor x = SparseTensor::fromCoordinates(1, randomUniqueCoords(1, 20, 50, 1), X);
  {
    // Keep values away from the kink so that the finite difference is well defined.
    for (Eigen::Index i = 0; i < X.size(); ++i)
      if (std::abs(X.data()[i]) < 0.1f)
        X.data()[i] = 0.5f;
    const FeatureMatrix y = relu(x.withFeatures(X)).features();
    const FeatureMatrix d = reluBackward(R, y);
    checkGradient(
        "relu", X.data(), d.data(), X.size(), [&]() { return dotLoss(relu(x.withFeatures(X)).features(), R); }, 1e-2f,
        1e-3, 100);
  }
  {
    const FeatureMatrix s = sigmoid(X);
    const FeatureMatrix d = sigmoidBackward(R, s);
    checkGradient(
        "sigmoid", X.data(), d.data(), X.size(), [&]() { return dotLoss(sigmoid(X), R); }, 1e-2f, 1e-3, 100);
    FeatureMatrix big(1, 2);
    big << 200.0f, -200.0f;
    const FeatureMatrix sb = sigmoid(big);
    CHECK(sb(0, 0) == 1.0f);
    CHECK(sb(0, 1) >= 0.0f);
    CHECK(std::isfinite(sb(0, 1)));
  }
  {
    const FeatureMatrix d = normalizeRowsBackward(R, X);
    checkGradient(
        "normalize", X.data(), d.data(), X.size(), [&]() { return dotLoss(normalizeRows(X), R); }, 1e-3f, 1e-2, 100);
    CHECK(normalizeRows(X).row(3).norm() == Approx(1.0).epsilon(1e-5));
  }
}

TEST_CASE("BasicBlock backward matches finite differences", "[sparse][gradients]")
{
  const int D = 3, n = 50, C = 4;
  for (float shift : {4.0f, 0.0f}) {
    INFO("BN bias shift " << shift << (shift > 0 ? " (no ReLU near its kink)" : " (active ReLUs)"));
    FeatureMatrix X = randomFeatures(n, C, 32);
    X.array() += shift;
    const SparseTensor x0 = SparseTensor::fromCoordinates(D, randomUniqueCoords(D, n, 2, 31), X);
    BasicBlock block("block1", D, C, 3, 1e-5f, 0.05f);
    std::vector<Parameter*> params;
    block.collectParameters(params);
    uint64_t seed = 40;
    for (Parameter* p : params)
      if (p->name().find("kernel") != std::string::npos)
        randomize(*p, seed++, 0.3f);
    for (int c = 0; c < C; ++c) {
      block.norm1.bias.data()[c] += shift;
      block.norm2.bias.data()[c] += shift;
    }
    BasicBlockCache cache;
    block.forward(x0, true, &cache);
    const FeatureMatrix R = randomFeatures(n, C, 33);
    const FeatureMatrix dX = block.backward(R, cache);
    auto loss = [&]() { return dotLoss(block.forward(x0.withFeatures(X), true).features(), R); };
    if (shift > 0) {
      checkGradient("block dX", X.data(), dX.data(), X.size(), loss, 1e-2f, 2e-3, 200);
      for (Parameter* p : params)
        if (p->trainable())
          checkGradient("block " + p->name(), p->data(), p->grad(), p->numel(), loss, 1e-2f, 2e-3, 40);
    } else {
      PooledCheck pool{1e-2, 0.9};
      pool.add("block dX", gradientErrors(X.data(), dX.data(), X.size(), loss, 2e-3f, 100, 1));
      for (Parameter* p : params)
        if (p->trainable())
          pool.add(p->name(), gradientErrors(p->data(), p->grad(), p->numel(), loss, 2e-3f, 20, 2));
      pool.finish();
    }
  }
}

namespace {
void checkNetwork(const ResUNetConfig& cfg, int n, int range, uint64_t seed, bool training, float shift)
{
  ResUNet net(cfg);
  net.initialize(seed);
  // Non-trivial BN affine parameters and running statistics; BN biases shifted by `shift`.
  for (Parameter* p : net.stateTensors()) {
    if (p->name().find(".bn.bias") != std::string::npos || p->name().find("final.bias") != std::string::npos) {
      randomize(*p, seed + p->numel(), 0.2f);
      if (p->name().find(".bn.bias") != std::string::npos)
        for (int64_t i = 0; i < p->numel(); ++i)
          p->data()[i] += shift;
    }
    if (p->name().find("running_mean") != std::string::npos)
      randomize(*p, seed + 3, 0.2f);
  }
  FeatureMatrix X = randomFeatures(n, cfg.in_channels, seed + 1);
  X.array() += shift;
  const SparseTensor x0 =
      SparseTensor::fromCoordinates(cfg.dimension, randomUniqueCoords(cfg.dimension, n, range, seed), X);
  net.zeroGrad();
  const SparseTensor y = net.forward(x0, training);
  REQUIRE(y.size() == n);
  const FeatureMatrix R = randomFeatures(n, cfg.out_channels, seed + 2);
  const FeatureMatrix dX = net.backward(R);
  auto loss = [&]() { return dotLoss(net.forward(x0.withFeatures(X), training).features(), R); };
  PooledCheck pool{1e-2, shift > 0 ? 0.98 : 0.9};
  pool.add("network dX", gradientErrors(X.data(), dX.data(), X.size(), loss, 2e-3f, 40, seed));
  for (Parameter* p : net.parameters()) {
    // A BN weight or bias moves every unit of its channel at once, so with active ReLUs its central
    // difference nearly always straddles kinks; BN parameters are covered by the kink-free run.
    if (shift == 0.0f && p->name().find(".bn.") != std::string::npos)
      continue;
    pool.add(p->name(), gradientErrors(p->data(), p->grad(), p->numel(), loss, 2e-3f, 9, seed + p->numel()));
  }
  pool.finish();
}

ResUNetConfig tiny3d()
{
  ResUNetConfig c;
  c.dimension = 3;
  c.in_channels = 2;
  c.out_channels = 3;
  c.conv1_kernel = 3;
  c.encoder_channels = {4, 5, 6};
  c.decoder_channels = {4, 3, 5};
  c.block_kernels = {3, 3, 1};
  c.down_kernels = {3, 3};
  c.normalize_output = true;
  return c;
}

ResUNetConfig tiny6d()
{
  ResUNetConfig c;
  c.dimension = 6;
  c.in_channels = 1;
  c.out_channels = 1;
  c.conv1_kernel = 3;
  c.encoder_channels = {3, 4};
  c.decoder_channels = {3, 4};
  c.block_kernels = {3, 3};
  c.down_kernels = {3};
  return c;
}
} // namespace

TEST_CASE("ResUNet backward matches finite differences (3-D, normalised output, training BN)", "[sparse][gradients]")
{
  SECTION("no ReLU near its kink") { checkNetwork(tiny3d(), 70, 4, 101, true, 4.0f); }
  SECTION("active ReLUs") { checkNetwork(tiny3d(), 70, 4, 101, true, 0.0f); }
}

TEST_CASE("ResUNet backward matches finite differences (6-D, eval BN)", "[sparse][gradients]")
{
  SECTION("no ReLU near its kink") { checkNetwork(tiny6d(), 60, 2, 202, false, 4.0f); }
  SECTION("active ReLUs") { checkNetwork(tiny6d(), 60, 2, 202, false, 0.0f); }
}
