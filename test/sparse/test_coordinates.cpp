// Coordinates, strided sets, kernel offsets and kernel maps (MinkowskiEngine conventions).
#include "sparse_test_utils.h"

#include <pcl_dgr/sparse/coordinate_manager.h>
#include <pcl_dgr/sparse/resunet.h>
#include <pcl_dgr/sparse/sparse_tensor.h>

#include <map>
#include <tuple>

#ifdef _OPENMP
#include <omp.h>
#endif

using namespace pcl_dgr::sparse;
using sparse_test::randomUniqueCoords;

TEST_CASE("coordinate set keeps first occurrences in input order", "[sparse][coordinates]")
{
  const std::vector<int32_t> c = {5, 1, -3, 2, 5, 1, 0, 0, -3, 2};
  std::vector<int32_t> inverse;
  auto set = CoordinateSet::build(2, 1, c.data(), 5, &inverse);
  REQUIRE(set->size() == 3);
  CHECK(std::vector<int32_t>(set->row(0), set->row(0) + 2) == std::vector<int32_t>{5, 1});
  CHECK(std::vector<int32_t>(set->row(1), set->row(1) + 2) == std::vector<int32_t>{-3, 2});
  CHECK(std::vector<int32_t>(set->row(2), set->row(2) + 2) == std::vector<int32_t>{0, 0});
  CHECK(inverse == std::vector<int32_t>{0, 1, 0, 2, 1});
  const int32_t q[2] = {0, 0}, absent[2] = {0, 1};
  CHECK(set->find(q) == 2);
  CHECK(set->find(absent) == -1);
}

TEST_CASE("input tensors reject duplicates; deduplicateCoordinates maps rows back", "[sparse][coordinates]")
{
  const std::vector<int32_t> c = {1, 2, 3, 4, 5, 6, 1, 2, 3, 4, 5, 6, 7, 8, 9, 1, 2, 3, 4, 5, 6};
  // Rows 0..2 with D = 6 ... here D = 3: rows (1,2,3),(4,5,6),(1,2,3),(4,5,6),(7,8,9),(1,2,3),(4,5,6)
  CHECK_THROWS_AS(SparseTensor::withOnes(3, c), std::invalid_argument);
  const Deduplication d = deduplicateCoordinates(3, c);
  CHECK(d.coordinates == std::vector<int32_t>{1, 2, 3, 4, 5, 6, 7, 8, 9});
  CHECK(d.first_row == std::vector<int64_t>{0, 1, 4});
  CHECK(d.unique_index == std::vector<int64_t>{0, 1, 0, 1, 2, 0, 1});
  const SparseTensor t = SparseTensor::withOnes(3, d.coordinates);
  CHECK(t.size() == 3);
}

TEST_CASE("bad inputs give clear exceptions", "[sparse][coordinates]")
{
  CHECK_THROWS_AS(SparseTensor::withOnes(7, std::vector<int32_t>(7, 0)), std::invalid_argument);
  CHECK_THROWS_AS(SparseTensor::withOnes(0, {}), std::invalid_argument);
  CHECK_THROWS_AS(SparseTensor::fromCoordinates(3, {1, 2, 3, 4}, FeatureMatrix::Ones(1, 1)), std::invalid_argument);
  CHECK_THROWS_AS(SparseTensor::fromCoordinates(3, {1, 2, 3}, FeatureMatrix::Ones(2, 1)), std::invalid_argument);
  CHECK_THROWS_AS(SparseTensor::withOnes(1, {kMaxAbsCoordinate + 1}), std::invalid_argument);
  const SparseTensor empty = SparseTensor::fromCoordinates(6, {}, FeatureMatrix(0, 1));
  CHECK(empty.size() == 0);
  CHECK(empty.channels() == 1);
}

TEST_CASE("kernel offset index: axis 0 varies fastest (ME order)", "[sparse][conventions]")
{
  // 2-D, k = 3: index = (o0 + 1) + 3 (o1 + 1)
  int o[2] = {-1, -1};
  CHECK(kernelOffsetIndex(o, 2, 3) == 0);
  o[0] = 1;
  o[1] = -1;
  CHECK(kernelOffsetIndex(o, 2, 3) == 2);
  o[0] = -1;
  o[1] = 1;
  CHECK(kernelOffsetIndex(o, 2, 3) == 6);
  // 6-D, k = 3: offset +1 on axis 5 only = (1,1,1,1,1,2) in base 3 = 364 + 243
  int o6[6] = {0, 0, 0, 0, 0, 1};
  CHECK(kernelOffsetIndex(o6, 6, 3) == 364 + 243);
  int back[6];
  for (int64_t k = 0; k < 729; k += 37) {
    kernelOffsetFromIndex(k, 6, 3, back);
    CHECK(kernelOffsetIndex(back, 6, 3) == k);
  }
  CHECK(kernelVolume(3, 6) == 729);
  CHECK(kernelVolume(5, 3) == 125);
  CHECK_THROWS_AS(kernelVolume(4, 3), std::invalid_argument);
}

TEST_CASE("strided coordinates are floor(c / s) * s, also for negatives", "[sparse][conventions]")
{
  const std::vector<int32_t> c = {-1, 0, 1, 1, 2, 3, 3, 3, -4, -3, -5, 7};
  auto mgr = std::make_shared<CoordinateManager>(2);
  mgr->setInput(CoordinateSet::build(2, 1, c.data(), 6));
  const CoordinateSet& s2 = mgr->stridedCoordinates(1, 2);
  std::vector<int32_t> expect = {-2, 0, 0, 0, 2, 2, -4, -4, -6, 6};
  CHECK(s2.data() == expect);
  CHECK(s2.tensorStride() == 2);
  const CoordinateSet& s4 = mgr->stridedCoordinates(2, 4);
  expect = {-4, 0, 0, 0, -4, -4, -8, 4};
  CHECK(s4.data() == expect);
  // Existing sets are reused (ME: one map per stride).
  CHECK(&mgr->stridedCoordinates(1, 2) == &s2);
}

namespace {
// O(N^2) reference: pairs (k, in, out) with c_in = c_out + o * s, sorted by (k, out).
std::vector<std::tuple<int64_t, int32_t, int32_t>> bruteForceMap(const CoordinateSet& in, const CoordinateSet& out,
                                                                 int k, int s)
{
  const int D = in.dimension(), r = k / 2;
  std::vector<std::tuple<int64_t, int32_t, int32_t>> pairs;
  for (int64_t u = 0; u < out.size(); ++u)
    for (int64_t i = 0; i < in.size(); ++i) {
      int o[kMaxDimension];
      bool ok = true;
      for (int d = 0; d < D && ok; ++d) {
        const int diff = in.row(i)[d] - out.row(u)[d];
        ok = diff % s == 0 && std::abs(diff / s) <= r;
        o[d] = diff / s;
      }
      if (ok)
        pairs.emplace_back(kernelOffsetIndex(o, D, k), static_cast<int32_t>(i), static_cast<int32_t>(u));
    }
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) {
    return std::get<0>(a) != std::get<0>(b) ? std::get<0>(a) < std::get<0>(b) : std::get<2>(a) < std::get<2>(b);
  });
  return pairs;
}

std::vector<std::tuple<int64_t, int32_t, int32_t>> flatten(const PairList& pl)
{
  std::vector<std::tuple<int64_t, int32_t, int32_t>> out;
  for (int64_t k = 0; k < pl.volume(); ++k)
    for (int64_t p = pl.begin[static_cast<size_t>(k)]; p < pl.begin[static_cast<size_t>(k + 1)]; ++p)
      out.emplace_back(k, pl.src[static_cast<size_t>(p)], pl.dst[static_cast<size_t>(p)]);
  return out;
}
} // namespace

TEST_CASE("kernel maps equal a brute-force search for every sub-space choice", "[sparse][kernel_map]")
{
  struct Case {
    int D, n, range;
  };
  for (const Case& cs : {Case{2, 80, 6}, Case{3, 250, 5}, Case{6, 400, 2}, Case{6, 300, 4}}) {
    const std::vector<int32_t> c = randomUniqueCoords(cs.D, cs.n, cs.range, 11 + cs.D);
    for (int m = 1; m <= cs.D; ++m) {
      CoordinateManager mgr(cs.D);
      mgr.setSubspaceDims(m);
      mgr.setInput(CoordinateSet::build(cs.D, 1, c.data(), cs.n));
      mgr.stridedCoordinates(1, 2);
      mgr.stridedCoordinates(2, 4);
      for (int k : {1, 3, 5}) {
        for (auto st : {std::make_pair(1, 1), std::make_pair(1, 2), std::make_pair(2, 2), std::make_pair(2, 4),
                        std::make_pair(4, 4)}) {
          if (cs.D == 6 && k == 5)
            continue; // 15625 offsets: covered in 2-D/3-D
          INFO("D=" << cs.D << " m=" << m << " k=" << k << " strides " << st.first << "->" << st.second);
          const KernelMap& map = mgr.kernelMap(st.first, st.second, k);
          const auto expect = bruteForceMap(mgr.coordinates(st.first), mgr.coordinates(st.second), k, st.first);
          CHECK(flatten(map.byOutput()) == expect);
          // byInput is the same relation grouped by offset and sorted by input row.
          auto t = flatten(map.byInput());
          std::vector<std::tuple<int64_t, int32_t, int32_t>> swapped;
          for (const auto& e : expect)
            swapped.emplace_back(std::get<0>(e), std::get<2>(e), std::get<1>(e));
          std::sort(swapped.begin(), swapped.end(), [](const auto& a, const auto& b) {
            return std::get<0>(a) != std::get<0>(b) ? std::get<0>(a) < std::get<0>(b) : std::get<2>(a) < std::get<2>(b);
          });
          CHECK(t == swapped);
        }
      }
    }
  }
}

TEST_CASE("per-point reference construction agrees with the cell-pair construction", "[sparse][kernel_map]")
{
  const std::vector<int32_t> c = randomUniqueCoords(6, 500, 3, 5);
  CoordinateManager mgr(6);
  mgr.setInput(CoordinateSet::build(6, 1, c.data(), 500));
  mgr.stridedCoordinates(1, 2);
  for (int s : {1, 2}) {
    SubspaceIndex idx(mgr.coordinates(s), 3);
    auto ref = KernelMap::buildPerPoint(mgr.coordinates(s), idx, mgr.coordinates(s), 3, s);
    CHECK(flatten(ref->byOutput()) == flatten(mgr.kernelMap(s, s, 3).byOutput()));
  }
}

TEST_CASE("kernel maps are cached and independent of the thread count", "[sparse][kernel_map]")
{
  const std::vector<int32_t> c = randomUniqueCoords(6, 6000, 6, 3);
  std::vector<std::tuple<int64_t, int32_t, int32_t>> reference;
  for (int threads : {1, 2, 3}) {
#ifdef _OPENMP
    omp_set_num_threads(threads);
#endif
    CoordinateManager mgr(6);
    mgr.setInput(CoordinateSet::build(6, 1, c.data(), 6000));
    mgr.stridedCoordinates(1, 2);
    const KernelMap& a = mgr.kernelMap(1, 1, 3);
    const KernelMap& b = mgr.kernelMap(1, 1, 3);
    CHECK(&a == &b);
    mgr.kernelMap(1, 2, 3);
    CHECK(mgr.cachedKernelMaps() == 2);
    auto flat = flatten(mgr.kernelMap(1, 2, 3).byOutput());
    auto f2 = flatten(a.byOutput());
    flat.insert(flat.end(), f2.begin(), f2.end());
    if (threads == 1)
      reference = flat;
    else
      CHECK(flat == reference);
  }
#ifdef _OPENMP
  omp_set_num_threads(2);
#endif
}

TEST_CASE("kernel maps prepared up front are the ones built on demand, and a forward asks for no other",
          "[sparse][kernel_map]")
{
  // The shipped preset: kernel-3 maps at strides 1, 2, 4 and the strided maps between 1-2-4-8
  // (its stride-8 blocks are pointwise).
  ResUNet net(ResUNetConfig::small(6, 1, 1, 3));
  net.initialize(5);
  const int n = 3000;
  const std::vector<int32_t> c = randomUniqueCoords(6, n, 9, 31);
  for (int threads : {1, 2}) {
#ifdef _OPENMP
    omp_set_num_threads(threads);
#endif
    const SparseTensor x = SparseTensor::withOnes(6, c);
    CoordinateManager& prepared = *x.manager();
    const std::vector<KernelMapRequest> requests = net.kernelMapRequests();
    prepared.prepareKernelMaps(requests);
    CHECK(prepared.cachedKernelMaps() == 6);
    net.infer(x);
    CHECK(prepared.cachedKernelMaps() == 6);

    CoordinateManager lazy(6);
    lazy.setInput(CoordinateSet::build(6, 1, c.data(), n));
    for (int s = 1; s < 8; s *= 2)
      lazy.stridedCoordinates(s, 2 * s);
    for (const KernelMapRequest& r : requests) {
      INFO("map " << r.in_stride << " -> " << r.out_stride << ", kernel " << r.kernel_size);
      const KernelMap& want = lazy.kernelMap(r.in_stride, r.out_stride, r.kernel_size);
      const KernelMap& got = prepared.kernelMap(r.in_stride, r.out_stride, r.kernel_size);
      CHECK(flatten(got.byOutput()) == flatten(want.byOutput()));
      if (r.by_input)
        CHECK(flatten(got.byInput()) == flatten(want.byInput()));
    }
  }
#ifdef _OPENMP
  omp_set_num_threads(2);
#endif
}
