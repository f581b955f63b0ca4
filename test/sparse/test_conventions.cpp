// Hand-computed cases for each MinkowskiEngine convention the port must reproduce
// (dgr-reference.md section 2.4). Weights W[k] = k + 1 make every offset index visible in the result.
#include "sparse_test_utils.h"

#include <pcl_dgr/sparse/activation.h>
#include <pcl_dgr/sparse/convolution.h>

using namespace pcl_dgr::sparse;
using sparse_test::spec;

namespace {

void setIndexWeights(Convolution& conv)
{
  float* w = conv.weight().data();
  for (int64_t i = 0; i < conv.weight().numel(); ++i)
    w[i] = static_cast<float>(i + 1);
}

FeatureMatrix column(std::initializer_list<float> v)
{
  FeatureMatrix f(static_cast<Eigen::Index>(v.size()), 1);
  Eigen::Index i = 0;
  for (float x : v)
    f(i++, 0) = x;
  return f;
}
} // namespace

TEST_CASE("convolution is a cross-correlation over offsets with axis 0 fastest", "[sparse][conventions]")
{
  // P0 = (0,0), P1 = (1,0), P2 = (0,1); out[u] = sum_o in[u + o] W[(o0+1) + 3 (o1+1)].
  const SparseTensor x = SparseTensor::fromCoordinates(2, {0, 0, 1, 0, 0, 1}, column({1, 10, 100}));
  Convolution conv("c", spec(2, 1, 1, 3, 1));
  setIndexWeights(conv);
  const SparseTensor y = conv.forward(x);
  REQUIRE(y.size() == 3);
  CHECK(y.features()(0, 0) == 1 * 5 + 10 * 6 + 100 * 8); // self k=4, P1 at (+1,0) k=5, P2 at (0,+1) k=7
  CHECK(y.features()(1, 0) == 1 * 4 + 10 * 5 + 100 * 7); // P0 at (-1,0) k=3, P2 at (-1,+1) k=6
  CHECK(y.features()(2, 0) == 1 * 2 + 10 * 3 + 100 * 5); // P0 at (0,-1) k=1, P1 at (+1,-1) k=2
  CHECK(y.tensorStride() == 1);
  CHECK(&y.coordinates() == &x.coordinates()); // stride-1 conv keeps the input coordinate map
}

TEST_CASE("kernel layout is [K, Cin, Cout] (row vector times matrix); 1x1 is [Cin, Cout] plus bias [1, Cout]",
          "[sparse][conventions]")
{
  FeatureMatrix f(1, 2);
  f << 1, 10;
  const SparseTensor x = SparseTensor::fromCoordinates(3, {4, -2, 7}, f);
  Convolution conv("c", spec(3, 2, 3, 3, 1));
  CHECK(conv.weight().shape() == std::vector<int64_t>{27, 2, 3});
  // Only the centre offset (13) has a pair: W[13] = [[1,2,3],[4,5,6]].
  float* w = conv.weight().data() + 13 * 6;
  for (int i = 0; i < 6; ++i)
    w[i] = static_cast<float>(i + 1);
  FeatureMatrix y = conv.forward(x).features();
  CHECK(y(0, 0) == 41);
  CHECK(y(0, 1) == 52);
  CHECK(y(0, 2) == 63);

  Convolution pw("final", spec(3, 2, 3, 1, 1, false, true));
  CHECK(pw.isPointwise());
  CHECK(pw.weight().shape() == std::vector<int64_t>{2, 3});
  CHECK(pw.bias().shape() == std::vector<int64_t>{1, 3});
  CHECK(pw.weight().name() == "final.kernel");
  CHECK(pw.bias().name() == "final.bias");
  for (int i = 0; i < 6; ++i)
    pw.weight().data()[i] = static_cast<float>(i + 1);
  pw.bias().data()[0] = 0.5f;
  pw.bias().data()[1] = -1.0f;
  pw.bias().data()[2] = 2.0f;
  y = pw.forward(x).features();
  CHECK(y(0, 0) == 41.5f);
  CHECK(y(0, 1) == 51.0f);
  CHECK(y(0, 2) == 65.0f);
}

namespace {
// a = (-1,0), b = (1,1), c = (2,3), d = (3,3) at stride 1.
SparseTensor caseInput()
{
  return SparseTensor::fromCoordinates(2, {-1, 0, 1, 1, 2, 3, 3, 3}, column({1, 10, 100, 1000}));
}
} // namespace

TEST_CASE("strided convolution: floor-to-stride outputs gather u + o * s_in", "[sparse][conventions]")
{
  const SparseTensor x = caseInput();
  Convolution down("down", spec(2, 1, 1, 3, 2));
  CHECK(down.weight().shape() == std::vector<int64_t>{9, 1, 1});
  setIndexWeights(down);
  const SparseTensor y = down.forward(x);
  REQUIRE(y.tensorStride() == 2);
  REQUIRE(y.size() == 3);
  // Output set floor(c / 2) * 2 in first-occurrence order: (-2,0), (0,0), (2,2).
  CHECK(y.coordinates().data() == std::vector<int32_t>{-2, 0, 0, 0, 2, 2});
  CHECK(y.features()(0, 0) == 1 * 6);                       // a at (+1,0): k=5
  CHECK(y.features()(1, 0) == 1 * 4 + 10 * 9);              // a at (-1,0): k=3; b at (+1,+1): k=8
  CHECK(y.features()(2, 0) == 10 * 1 + 100 * 8 + 1000 * 9); // b (-1,-1) k=0; c (0,+1) k=7; d (+1,+1) k=8
}

TEST_CASE("offsets are scaled by the tensor stride", "[sparse][conventions]")
{
  const SparseTensor x = caseInput();
  Convolution down("down", spec(2, 1, 1, 3, 2));
  setIndexWeights(down);
  const SparseTensor s2 = down.forward(x).withFeatures(column({1, 10, 100}));
  Convolution block("block", spec(2, 1, 1, 3, 1));
  setIndexWeights(block);
  const SparseTensor y = block.forward(s2);
  CHECK(y.tensorStride() == 2);
  // U0=(-2,0), U1=(0,0), U2=(2,2): neighbours at u + 2 o.
  CHECK(y.features()(0, 0) == 1 * 5 + 10 * 6);           // U1 at (+1,0)
  CHECK(y.features()(1, 0) == 1 * 4 + 10 * 5 + 100 * 9); // U0 (-1,0), U2 (+1,+1)
  CHECK(y.features()(2, 0) == 10 * 1 + 100 * 5);         // U1 (-1,-1)
}

TEST_CASE("transposed convolution writes onto the encoder's set through the swapped strided map",
          "[sparse][conventions]")
{
  const SparseTensor x = caseInput();
  Convolution down("down", spec(2, 1, 1, 3, 2));
  const SparseTensor coarse = down.forward(x).withFeatures(column({1, 10, 100}));
  Convolution up("up", spec(2, 1, 1, 3, 2, true));
  CHECK(up.weight().shape() == std::vector<int64_t>{9, 1, 1});
  setIndexWeights(up);
  const SparseTensor y = up.forward(coarse);
  REQUIRE(y.tensorStride() == 1);
  CHECK(&y.coordinates() == &x.coordinates()); // reuses the stride-1 set and its row order
  // out[f] = sum_c in[c] W[k(f - c)]
  CHECK(y.features()(0, 0) == 1 * 6 + 10 * 4);   // a: U0 at o=(+1,0) k=5, U1 at o=(-1,0) k=3
  CHECK(y.features()(1, 0) == 10 * 9 + 100 * 1); // b: U1 o=(+1,+1) k=8, U2 o=(-1,-1) k=0
  CHECK(y.features()(2, 0) == 100 * 8);          // c: U2 o=(0,+1)
  CHECK(y.features()(3, 0) == 100 * 9);          // d: U2 o=(+1,+1)
  // The map is literally the transpose of the strided map (ME caches and reuses it).
  CHECK(x.manager()->cachedKernelMaps() == 1);

  // No set at the target stride: a clear error (ME would need the encoder's map at that stride).
  const SparseTensor lone = SparseTensor::withOnes(2, {0, 0, 5, 5});
  const SparseTensor s4 = Convolution("d4", spec(2, 1, 1, 3, 4)).forward(lone); // stride 1 -> 4 directly
  CHECK(s4.tensorStride() == 4);
  CHECK_THROWS_AS(Convolution("u2", spec(2, 1, 1, 3, 2, true)).forward(s4), std::invalid_argument);
  CHECK_NOTHROW(Convolution("u4", spec(2, 1, 1, 3, 4, true)).forward(s4));
}

TEST_CASE("concatenation puts the first tensor's channels first (decoder, then skip)", "[sparse][conventions]")
{
  FeatureMatrix a(2, 1), b(2, 2);
  a << 1, 2;
  b << 3, 4, 5, 6;
  const SparseTensor x = SparseTensor::fromCoordinates(1, {0, 1}, a);
  const SparseTensor c = concatenate(x, x.withFeatures(b));
  FeatureMatrix expect(2, 3);
  expect << 1, 3, 4, 2, 5, 6;
  CHECK(c.features() == expect);
  const SparseTensor other = SparseTensor::fromCoordinates(1, {0, 1}, a);
  CHECK_THROWS_AS(concatenate(x, other), std::invalid_argument);
}

TEST_CASE("layers reject mismatched inputs with clear errors", "[sparse][conventions]")
{
  const SparseTensor x = SparseTensor::withOnes(3, {0, 0, 0, 1, 0, 0}, 2);
  Convolution conv("c", spec(3, 3, 4, 3, 1));
  CHECK_THROWS_AS(conv.forward(x), std::invalid_argument);
  Convolution conv6("c6", spec(6, 2, 4, 3, 1));
  CHECK_THROWS_AS(conv6.forward(x), std::invalid_argument);
  CHECK_THROWS_AS(Convolution("even", spec(3, 1, 1, 4, 1)), std::invalid_argument);
  CHECK_THROWS_AS(Convolution("stride3", spec(3, 1, 1, 3, 3)), std::invalid_argument);
  // Empty tensors flow through.
  const SparseTensor e = SparseTensor::fromCoordinates(3, {}, FeatureMatrix(0, 2));
  Convolution c2("c2", spec(3, 2, 4, 3, 2));
  const SparseTensor y = c2.forward(e);
  CHECK(y.size() == 0);
  CHECK(y.channels() == 4);
}
