#include <pcl_dgr/sparse/kernel_map.h>

#include <algorithm>
#include <cstring>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_dgr {
namespace sparse {

int64_t kernelVolume(int kernel_size, int dimension)
{
  if (kernel_size < 1 || kernel_size % 2 == 0)
    throw std::invalid_argument("kernel size must be odd and >= 1, got " + std::to_string(kernel_size));
  int64_t v = 1;
  for (int d = 0; d < dimension; ++d) {
    v *= kernel_size;
    if (v > (int64_t(1) << 31))
      throw std::invalid_argument("kernel volume too large");
  }
  return v;
}

int64_t kernelOffsetIndex(const int* offset, int dimension, int kernel_size)
{
  const int r = kernel_size / 2;
  int64_t idx = 0, scale = 1;
  for (int d = 0; d < dimension; ++d) {
    idx += static_cast<int64_t>(offset[d] + r) * scale;
    scale *= kernel_size;
  }
  return idx;
}

void kernelOffsetFromIndex(int64_t index, int dimension, int kernel_size, int* offset)
{
  const int r = kernel_size / 2;
  for (int d = 0; d < dimension; ++d) {
    offset[d] = static_cast<int>(index % kernel_size) - r;
    index /= kernel_size;
  }
}

// ------------------------------------------------------------------------------------------------
namespace {
uint64_t capacityFor(int64_t n)
{
  uint64_t cap = 16;
  while (cap < static_cast<uint64_t>(n) * 2)
    cap <<= 1;
  return cap;
}
} // namespace

SubspaceIndex::SubspaceIndex(const CoordinateSet& set, int subspace_dims)
    : dimension_(set.dimension()), m_(std::max(1, std::min(subspace_dims, set.dimension())))
{
  const int D = dimension_, m = m_, rest = D - m;
  const int64_t n = set.size();
  const uint64_t cap = capacityFor(n);
  slots_.assign(cap, 0);
  mask_ = cap - 1;
  std::vector<int32_t> cell_of(static_cast<size_t>(n));
  std::vector<int64_t> counts;
  for (int64_t i = 0; i < n; ++i) {
    const int32_t* c = set.row(i);
    const uint64_t h = hashCoordinates(c, m);
    const uint64_t tag = h >> 32;
    uint64_t pos = h & mask_;
    int64_t cell = -1;
    while (true) {
      const uint64_t slot = slots_[pos];
      if (slot == 0)
        break;
      if ((slot >> 32) == tag) {
        const int64_t k = static_cast<int64_t>(slot & 0xFFFFFFFFull) - 1;
        if (std::memcmp(cell_keys_.data() + k * m, c, sizeof(int32_t) * m) == 0) {
          cell = k;
          break;
        }
      }
      pos = (pos + 1) & mask_;
    }
    if (cell < 0) {
      cell = static_cast<int64_t>(counts.size());
      counts.push_back(0);
      cell_keys_.insert(cell_keys_.end(), c, c + m);
      slots_[pos] = (tag << 32) | static_cast<uint64_t>(cell + 1);
    }
    cell_of[static_cast<size_t>(i)] = static_cast<int32_t>(cell);
    ++counts[static_cast<size_t>(cell)];
  }
  cell_begin_.assign(counts.size() + 1, 0);
  for (size_t k = 0; k < counts.size(); ++k)
    cell_begin_[k + 1] = cell_begin_[k] + counts[k];
  rows_.resize(static_cast<size_t>(n));
  rest_.resize(static_cast<size_t>(n * rest));
  std::vector<int64_t> fill(cell_begin_.begin(), cell_begin_.end() - 1);
  for (int64_t i = 0; i < n; ++i) {
    const int64_t e = fill[static_cast<size_t>(cell_of[static_cast<size_t>(i)])]++;
    rows_[static_cast<size_t>(e)] = static_cast<int32_t>(i);
    if (rest > 0)
      std::memcpy(rest_.data() + e * rest, set.row(i) + m, sizeof(int32_t) * rest);
  }
  // Entries of a cell sorted by their first remaining coordinate: neighbour scans then sweep a
  // window on that axis instead of comparing every pair of entries of two dense cells.
  if (rest > 0) {
    std::vector<int64_t> order;
    std::vector<int32_t> tmp_rows, tmp_rest;
    for (size_t c = 0; c + 1 < cell_begin_.size(); ++c) {
      const int64_t b = cell_begin_[c], e = cell_begin_[c + 1];
      if (e - b < 2)
        continue;
      order.resize(static_cast<size_t>(e - b));
      for (int64_t q = b; q < e; ++q)
        order[static_cast<size_t>(q - b)] = q;
      std::sort(order.begin(), order.end(), [&](int64_t x, int64_t y) {
        const int32_t rx = rest_[static_cast<size_t>(x * rest)], ry = rest_[static_cast<size_t>(y * rest)];
        return rx != ry ? rx < ry : rows_[static_cast<size_t>(x)] < rows_[static_cast<size_t>(y)];
      });
      tmp_rows.resize(order.size());
      tmp_rest.resize(order.size() * static_cast<size_t>(rest));
      for (size_t q = 0; q < order.size(); ++q) {
        tmp_rows[q] = rows_[static_cast<size_t>(order[q])];
        std::memcpy(tmp_rest.data() + q * rest, rest_.data() + order[q] * rest, sizeof(int32_t) * rest);
      }
      std::memcpy(rows_.data() + b, tmp_rows.data(), sizeof(int32_t) * tmp_rows.size());
      std::memcpy(rest_.data() + b * rest, tmp_rest.data(), sizeof(int32_t) * tmp_rest.size());
    }
  }
}

// ------------------------------------------------------------------------------------------------
KernelMap::KernelMap(int64_t num_inputs, int64_t num_outputs, PairList by_output)
    : num_inputs_(num_inputs), num_outputs_(num_outputs), by_output_(std::move(by_output))
{}

namespace {
struct Triple {
  int32_t k, in, out;
};

// Exact division test and quotient for the filtered axes; strides are powers of two in practice.
struct StrideDiv {
  int32_t s;
  int shift;
  bool pow2;
  explicit StrideDiv(int32_t stride) : s(stride), shift(0), pow2((stride & (stride - 1)) == 0)
  {
    while (pow2 && (1 << shift) < stride)
      ++shift;
  }
  // Quotient of diff / s if exact, else a value outside any kernel (INT32_MIN).
  int32_t quotient(int32_t diff) const
  {
    if (pow2)
      return (diff & (s - 1)) ? INT32_MIN : (diff >> shift);
    return (diff % s) ? INT32_MIN : diff / s;
  }
};

// Groups pairs by offset and sorts them by output row within each offset (two stable counting
// sorts), whatever order the threads produced them in.
PairList sortTriples(const std::vector<std::vector<Triple>>& parts, int64_t K, int64_t n_out)
{
  int64_t total = 0;
  for (const auto& part : parts)
    total += static_cast<int64_t>(part.size());
  std::vector<int64_t> out_begin(static_cast<size_t>(n_out + 1), 0);
  for (const auto& part : parts)
    for (const Triple& p : part)
      ++out_begin[static_cast<size_t>(p.out) + 1];
  for (int64_t i = 0; i < n_out; ++i)
    out_begin[static_cast<size_t>(i + 1)] += out_begin[static_cast<size_t>(i)];
  std::vector<Triple> by_out(static_cast<size_t>(total));
  for (const auto& part : parts)
    for (const Triple& p : part)
      by_out[static_cast<size_t>(out_begin[static_cast<size_t>(p.out)]++)] = p;
  PairList pl;
  pl.begin.assign(static_cast<size_t>(K + 1), 0);
  for (const Triple& p : by_out)
    ++pl.begin[static_cast<size_t>(p.k) + 1];
  for (int64_t k = 0; k < K; ++k)
    pl.begin[static_cast<size_t>(k + 1)] += pl.begin[static_cast<size_t>(k)];
  pl.src.resize(static_cast<size_t>(total));
  pl.dst.resize(static_cast<size_t>(total));
  std::vector<int64_t> fill(pl.begin.begin(), pl.begin.end() - 1);
  for (const Triple& p : by_out) {
    const int64_t pos = fill[static_cast<size_t>(p.k)]++;
    pl.src[static_cast<size_t>(pos)] = p.in;
    pl.dst[static_cast<size_t>(pos)] = p.out;
  }
  return pl;
}
} // namespace

std::unique_ptr<KernelMap> KernelMap::buildPerPoint(const CoordinateSet& in, const SubspaceIndex& in_index,
                                                    const CoordinateSet& out, int kernel_size, int region_stride)
{
  const int D = in.dimension();
  if (out.dimension() != D)
    throw std::invalid_argument("KernelMap: input and output dimensions differ");
  const int64_t K = kernelVolume(kernel_size, D);
  const int r = kernel_size / 2;
  const int m = in_index.subspaceDims();
  const int64_t n_out = out.size();
  const StrideDiv div(region_stride);
  int64_t pow_k[kMaxDimension + 1];
  pow_k[0] = 1;
  for (int d = 1; d <= D; ++d)
    pow_k[d] = pow_k[d - 1] * kernel_size;
  const int64_t cells = pow_k[m];

  const int threads = n_out > 2048 ? maxThreads() : 1;
  std::vector<std::vector<Triple>> parts(static_cast<size_t>(threads));

#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
#endif
  for (int t = 0; t < threads; ++t) {
    const int64_t u0 = n_out * t / threads, u1 = n_out * (t + 1) / threads;
    // A vector of the thread's own: the headers in `parts` share a cache line, and every
    // push_back would write it.
    std::vector<Triple> pairs;
    pairs.reserve(static_cast<size_t>((u1 - u0) * 4));
    int32_t key[kMaxDimension];
    int o[kMaxDimension];
    for (int64_t u = u0; u < u1; ++u) {
      const int32_t* cu = out.row(u);
      for (int d = 0; d < m; ++d)
        o[d] = -r;
      for (int64_t cell = 0; cell < cells; ++cell) {
        int64_t base = 0;
        for (int d = 0; d < m; ++d) {
          key[d] = cu[d] + o[d] * region_stride;
          base += static_cast<int64_t>(o[d] + r) * pow_k[d];
        }
        int64_t b, e;
        if (in_index.lookup(key, b, e)) {
          for (; b < e; ++b) {
            const int32_t* rest = in_index.entryRest(b);
            int64_t idx = base;
            bool ok = true;
            for (int d = m; d < D; ++d) {
              const int32_t q = div.quotient(rest[d - m] - cu[d]);
              if (q < -r || q > r) {
                ok = false;
                break;
              }
              idx += static_cast<int64_t>(q + r) * pow_k[d];
            }
            if (ok)
              pairs.push_back({static_cast<int32_t>(idx), in_index.entryRow(b), static_cast<int32_t>(u)});
          }
        }
        // Next sub-space offset, axis 0 fastest.
        for (int d = 0; d < m; ++d) {
          if (++o[d] <= r)
            break;
          o[d] = -r;
        }
      }
    }
    parts[static_cast<size_t>(t)] = std::move(pairs);
  }

  return std::unique_ptr<KernelMap>(new KernelMap(in.size(), n_out, sortTriples(parts, K, n_out)));
}

namespace {
// Offsets of the sub-space part, for every flat sub-space index j < k^m.
std::vector<int> subspaceOffsets(int m, int kernel_size)
{
  int64_t cells = 1;
  for (int d = 0; d < m; ++d)
    cells *= kernel_size;
  std::vector<int> o(static_cast<size_t>(cells * m));
  for (int64_t j = 0; j < cells; ++j)
    kernelOffsetFromIndex(j, m, kernel_size, o.data() + j * m);
  return o;
}
} // namespace

namespace {

// Candidate scan between the entries of two cells, specialised on the number of filtered axes.
// All coordinates are multiples of the region stride s (input stride s, output stride a multiple
// of it), so a difference only needs a shift (or division) and a range test; the three tests are
// combined without branches, leaving one well-predicted branch per candidate.
struct ScanContext {
  int r;
  uint32_t k;
  int shift; // log2(s) when s is a power of two, else -1
  int32_t s;
  int64_t pow_k[kMaxDimension + 1];
  int m;
};

template <int REST>
inline int64_t restOffset(const ScanContext& cx, const int32_t* ra, const int32_t* rb, bool& ok)
{
  int64_t idx = 0;
  uint32_t bad = 0;
  for (int d = 0; d < REST; ++d) {
    const int32_t diff = ra[d] - rb[d];
    const int32_t q = cx.shift >= 0 ? (diff >> cx.shift) : diff / cx.s;
    const uint32_t u = static_cast<uint32_t>(q + cx.r);
    bad |= static_cast<uint32_t>(u >= cx.k);
    idx += static_cast<int64_t>(u) * cx.pow_k[cx.m + d];
  }
  ok = bad == 0;
  return idx;
}

// Symmetric map (same set): entries [eb, ee) of a cell against entries [fb, fe) of the neighbour
// cell at sub-space offset index j (f = e + o * s); both directions are emitted.
template <int REST>
void scanSymmetric(const ScanContext& cx, const SubspaceIndex& idx, int64_t eb, int64_t ee, int64_t fb, int64_t fe,
                   int64_t j, int64_t K, bool same_cell, std::vector<Triple>& pairs)
{
  const int32_t reach = cx.r * cx.s; // largest |difference| on a filtered axis
  int64_t lo = fb, hi = fb;
  for (int64_t e = eb; e < ee; ++e) {
    const int32_t* re = idx.entryRest(e);
    const int32_t row = idx.entryRow(e);
    int64_t f0 = fb, f1 = fe;
    if (REST > 0) {
      // Both cells are sorted on the first filtered axis: a sliding window of candidates.
      while (lo < fe && idx.entryRest(lo)[0] < re[0] - reach)
        ++lo;
      if (hi < lo)
        hi = lo;
      while (hi < fe && idx.entryRest(hi)[0] <= re[0] + reach)
        ++hi;
      f0 = lo;
      f1 = hi;
    }
    if (same_cell)
      f0 = std::max(f0, e + 1);
    for (int64_t f = f0; f < f1; ++f) {
      bool ok;
      const int64_t k = j + restOffset<REST>(cx, idx.entryRest(f), re, ok);
      if (!ok)
        continue;
      pairs.push_back({static_cast<int32_t>(k), idx.entryRow(f), row});
      pairs.push_back({static_cast<int32_t>(K - 1 - k), row, idx.entryRow(f)});
    }
  }
}

// Strided map: input entries [eb, ee) against output entries [fb, fe) (in = out + o * s).
template <int REST>
void scanStrided(const ScanContext& cx, const SubspaceIndex& in_idx, const SubspaceIndex& out_idx, int64_t eb,
                 int64_t ee, int64_t fb, int64_t fe, int64_t j, std::vector<Triple>& pairs)
{
  const int32_t reach = cx.r * cx.s;
  int64_t lo = fb, hi = fb;
  for (int64_t e = eb; e < ee; ++e) {
    const int32_t* re = in_idx.entryRest(e);
    const int32_t row = in_idx.entryRow(e);
    int64_t f0 = fb, f1 = fe;
    if (REST > 0) {
      while (lo < fe && out_idx.entryRest(lo)[0] < re[0] - reach)
        ++lo;
      if (hi < lo)
        hi = lo;
      while (hi < fe && out_idx.entryRest(hi)[0] <= re[0] + reach)
        ++hi;
      f0 = lo;
      f1 = hi;
    }
    for (int64_t f = f0; f < f1; ++f) {
      bool ok;
      const int64_t k = j + restOffset<REST>(cx, re, out_idx.entryRest(f), ok);
      if (ok)
        pairs.push_back({static_cast<int32_t>(k), row, out_idx.entryRow(f)});
    }
  }
}

template <int REST>
void buildCells(const ScanContext& cx, const SubspaceIndex& in_idx, const SubspaceIndex& out_idx, bool symmetric,
                int64_t K, const std::vector<int>& sub_off, int64_t sub_cells, int32_t out_stride, int64_t c0,
                int64_t c1, std::vector<Triple>& pairs)
{
  const int m = cx.m;
  const int32_t out_mask = (out_stride & (out_stride - 1)) == 0 ? out_stride - 1 : -1;
  int32_t key[kMaxDimension];
  const int64_t centre_sub = (sub_cells - 1) / 2;
  for (int64_t c = c0; c < c1; ++c) {
    const int32_t* ck = in_idx.cellKey(c);
    const int64_t eb = in_idx.cellBegin(c), ee = in_idx.cellBegin(c + 1);
    if (symmetric) {
      // Centre cell: self pairs, and each unordered pair of distinct points once.
      for (int64_t e = eb; e < ee; ++e)
        pairs.push_back({static_cast<int32_t>((K - 1) / 2), in_idx.entryRow(e), in_idx.entryRow(e)});
      scanSymmetric<REST>(cx, in_idx, eb, ee, eb, ee, centre_sub, K, true, pairs);
      // Neighbour cells in the positive half of the sub-space offsets: each cell pair once.
      for (int64_t j = centre_sub + 1; j < sub_cells; ++j) {
        const int* o = sub_off.data() + j * m;
        for (int d = 0; d < m; ++d)
          key[d] = ck[d] + o[d] * cx.s;
        int64_t fb, fe;
        if (in_idx.lookup(key, fb, fe))
          scanSymmetric<REST>(cx, in_idx, eb, ee, fb, fe, j, K, false, pairs);
      }
    } else {
      // Input cell c reaches the output cells u = c - o * s that are multiples of the output stride:
      // per axis 1 or 2 of the 3 offsets for k = 3, stride 2. Enumerate only those.
      int valid_o[kMaxDimension][16];
      int n_valid[kMaxDimension];
      bool any = true;
      for (int d = 0; d < m; ++d) {
        n_valid[d] = 0;
        for (int o = -cx.r; o <= cx.r; ++o) {
          const int32_t u = ck[d] - o * cx.s;
          if ((out_mask >= 0 ? (u & out_mask) : (u % out_stride)) == 0 && n_valid[d] < 16)
            valid_o[d][n_valid[d]++] = o;
        }
        any = any && n_valid[d] > 0;
      }
      if (!any)
        continue;
      int pos[kMaxDimension] = {0};
      while (true) {
        int64_t j = 0;
        for (int d = 0; d < m; ++d) {
          const int o = valid_o[d][pos[d]];
          key[d] = ck[d] - o * cx.s;
          j += static_cast<int64_t>(o + cx.r) * cx.pow_k[d];
        }
        int64_t fb, fe;
        if (out_idx.lookup(key, fb, fe))
          scanStrided<REST>(cx, in_idx, out_idx, eb, ee, fb, fe, j, pairs);
        int d = 0;
        for (; d < m; ++d) {
          if (++pos[d] < n_valid[d])
            break;
          pos[d] = 0;
        }
        if (d == m)
          break;
      }
    }
  }
}

} // namespace

std::unique_ptr<KernelMap> KernelMap::build(const CoordinateSet& in, const SubspaceIndex& in_index,
                                            const CoordinateSet& out, const SubspaceIndex& out_index, int kernel_size,
                                            int region_stride)
{
  const int D = in.dimension();
  if (out.dimension() != D)
    throw std::invalid_argument("KernelMap: input and output dimensions differ");
  const int m = in_index.subspaceDims();
  if (out_index.subspaceDims() != m)
    throw std::invalid_argument("KernelMap: sub-space indexes differ");
  if (in.tensorStride() % region_stride != 0 || out.tensorStride() % region_stride != 0)
    throw std::invalid_argument("KernelMap: set strides must be multiples of the region stride");
  const int64_t K = kernelVolume(kernel_size, D);
  ScanContext cx;
  cx.r = kernel_size / 2;
  cx.k = static_cast<uint32_t>(kernel_size);
  cx.s = region_stride;
  cx.m = m;
  cx.shift = -1;
  if ((region_stride & (region_stride - 1)) == 0) {
    cx.shift = 0;
    while ((1 << cx.shift) < region_stride)
      ++cx.shift;
  }
  cx.pow_k[0] = 1;
  for (int d = 1; d <= D; ++d)
    cx.pow_k[d] = cx.pow_k[d - 1] * kernel_size;
  const int64_t sub_cells = cx.pow_k[m];
  const std::vector<int> sub_off = subspaceOffsets(m, kernel_size);
  const bool symmetric = &in == &out;
  const int64_t n_cells = in_index.cellCount();
  const int threads = (n_cells > 256 && in.size() > 4096) ? maxThreads() : 1;
  std::vector<std::vector<Triple>> parts(static_cast<size_t>(threads));
  const int32_t out_stride = out.tensorStride();

#ifdef _OPENMP
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
#endif
  for (int t = 0; t < threads; ++t) {
    const int64_t c0 = n_cells * t / threads, c1 = n_cells * (t + 1) / threads;
    std::vector<Triple> pairs; // the thread's own, as in buildPerPoint
    pairs.reserve(static_cast<size_t>((in_index.cellBegin(c1) - in_index.cellBegin(c0)) * 3));
#define PCL_DGR_BUILD_CELLS(R)                                                                                         \
  buildCells<R>(cx, in_index, out_index, symmetric, K, sub_off, sub_cells, out_stride, c0, c1, pairs)
    switch (D - m) {
    case 0: PCL_DGR_BUILD_CELLS(0); break;
    case 1: PCL_DGR_BUILD_CELLS(1); break;
    case 2: PCL_DGR_BUILD_CELLS(2); break;
    case 3: PCL_DGR_BUILD_CELLS(3); break;
    case 4: PCL_DGR_BUILD_CELLS(4); break;
    default: PCL_DGR_BUILD_CELLS(5); break;
    }
#undef PCL_DGR_BUILD_CELLS
    parts[static_cast<size_t>(t)] = std::move(pairs);
  }
  return std::unique_ptr<KernelMap>(new KernelMap(in.size(), out.size(), sortTriples(parts, K, out.size())));
}

const PairList& KernelMap::byInput() const
{
  if (by_input_)
    return *by_input_;
  const PairList& f = by_output_;
  const int64_t K = f.volume(), P = f.size();
  std::unique_ptr<PairList> t(new PairList);
  t->begin = f.begin; // same number of pairs per offset
  t->src.resize(static_cast<size_t>(P));
  t->dst.resize(static_cast<size_t>(P));
  // Pairs in order of input row (stable counting sort), then placed into their offset's segment:
  // within an offset they end up sorted by input row.
  std::vector<int64_t> row_begin(static_cast<size_t>(num_inputs_ + 1), 0);
  for (int64_t p = 0; p < P; ++p)
    ++row_begin[static_cast<size_t>(f.src[static_cast<size_t>(p)]) + 1];
  for (int64_t i = 0; i < num_inputs_; ++i)
    row_begin[static_cast<size_t>(i + 1)] += row_begin[static_cast<size_t>(i)];
  std::vector<int32_t> order(static_cast<size_t>(P));
  std::vector<int32_t> koff(static_cast<size_t>(P));
  for (int64_t k = 0; k < K; ++k)
    for (int64_t p = f.begin[static_cast<size_t>(k)]; p < f.begin[static_cast<size_t>(k + 1)]; ++p) {
      koff[static_cast<size_t>(p)] = static_cast<int32_t>(k);
      order[static_cast<size_t>(row_begin[static_cast<size_t>(f.src[static_cast<size_t>(p)])]++)] =
          static_cast<int32_t>(p);
    }
  std::vector<int64_t> fill(f.begin.begin(), f.begin.end() - 1);
  for (int64_t q = 0; q < P; ++q) {
    const int32_t p = order[static_cast<size_t>(q)];
    const int64_t pos = fill[static_cast<size_t>(koff[static_cast<size_t>(p)])]++;
    t->src[static_cast<size_t>(pos)] = f.dst[static_cast<size_t>(p)];
    t->dst[static_cast<size_t>(pos)] = f.src[static_cast<size_t>(p)];
  }
  by_input_ = std::move(t);
  return *by_input_;
}

} // namespace sparse
} // namespace pcl_dgr
