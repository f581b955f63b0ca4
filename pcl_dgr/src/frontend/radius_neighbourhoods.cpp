#include <pcl_dgr/frontend/radius_neighbourhoods.h>

#include "../cell_hash.h"
#include "../cpu_features.h"

#include <algorithm>
#include <limits>
#include <cmath>
#include <numeric>
#include <stdexcept>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define PCL_DGR_RADIUS_AVX2 1
#endif

namespace pcl_dgr {
namespace frontend {

namespace {

struct Cell {
  std::int64_t x = 0, y = 0, z = 0;
  bool operator==(const Cell& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator<(const Cell& o) const { return x != o.x ? x < o.x : (y != o.y ? y < o.y : z < o.z); }
};

std::uint64_t hashCell(const Cell& c) { return pcl_dgr::detail::hashCell3(c.x, c.y, c.z); }

// Occupied cells in an open-addressing table; each holds a range of the cell-sorted point order.
class CellTable {
public:
  struct Slot {
    Cell cell;
    std::uint32_t begin = 0, end = 0; // begin == end: empty
  };

  explicit CellTable(std::size_t cells)
  {
    std::size_t size = 16;
    while (size < 2 * cells)
      size *= 2;
    slots_.resize(size);
    mask_ = size - 1;
  }
  void insert(const Cell& c, std::uint32_t begin, std::uint32_t end)
  {
    for (std::uint64_t s = hashCell(c) & mask_;; s = (s + 1) & mask_)
      if (slots_[s].begin == slots_[s].end) {
        slots_[s] = {c, begin, end};
        return;
      }
  }
  const Slot* find(const Cell& c) const
  {
    for (std::uint64_t s = hashCell(c) & mask_;; s = (s + 1) & mask_) {
      const Slot& slot = slots_[s];
      if (slot.begin == slot.end)
        return nullptr;
      if (slot.cell == c)
        return &slot;
    }
  }

private:
  std::vector<Slot> slots_;
  std::uint64_t mask_ = 0;
};

// The candidates of one grid cell's queries, gathered from the 27 cells around it: coordinates in
// separate arrays and input indices, padded to a multiple of 8 with points too far to be kept.
struct Candidates {
  std::vector<float> x, y, z;
  std::vector<int> index;
  void clear()
  {
    x.clear();
    y.clear();
    z.clear();
    index.clear();
  }
  void push(const Eigen::Vector3f& p, int i)
  {
    x.push_back(p.x());
    y.push_back(p.y());
    z.push_back(p.z());
    index.push_back(i);
  }
  std::size_t pad()
  {
    const std::size_t n = index.size();
    while (index.size() % 8 != 0)
      push(Eigen::Vector3f::Constant(1e30f), -1); // squared distance +inf: never kept
    return n;
  }
};

// Writes the candidates within the radius of (px, py, pz) to out_index / out_distance: those
// within the inner radius first, then the others, each part in candidate order; returns how many,
// and the inner ones' count in `inner`. The outputs need room for candidates + 8 entries.
using KeepFunction = std::size_t (*)(const Candidates& c, float px, float py, float pz, float inner2, float r2,
                                     float* scratch, int* out_index, float* out_distance, std::size_t& inner);

std::size_t keepGeneric(const Candidates& c, float px, float py, float pz, float inner2, float r2, float* d,
                        int* out_index, float* out_distance, std::size_t& inner)
{
  const std::size_t n = c.index.size();
  const float* __restrict x = c.x.data();
  const float* __restrict y = c.y.data();
  const float* __restrict z = c.z.data();
  for (std::size_t m = 0; m < n; ++m) {
    const float ex = x[m] - px, ey = y[m] - py, ez = z[m] - pz;
    d[m] = ex * ex + ey * ey + ez * ez;
  }
  // Branch-free compaction writes one slot past the last kept entry.
  std::size_t kept = 0;
  for (std::size_t m = 0; m < n; ++m) {
    out_index[kept] = c.index[m];
    out_distance[kept] = d[m];
    kept += d[m] <= inner2 ? 1 : 0;
  }
  inner = kept;
  for (std::size_t m = 0; m < n; ++m) {
    out_index[kept] = c.index[m];
    out_distance[kept] = d[m];
    kept += (d[m] > inner2) & (d[m] <= r2) ? 1 : 0;
  }
  return kept;
}

#ifdef PCL_DGR_RADIUS_AVX2
// For every 8-bit mask, the lanes it selects, in order: the permutation that packs them to the front.
struct PackTable {
  alignas(32) std::int32_t lanes[256][8];
  PackTable()
  {
    for (int mask = 0; mask < 256; ++mask) {
      int k = 0;
      for (int lane = 0; lane < 8; ++lane)
        if (mask & (1 << lane))
          lanes[mask][k++] = lane;
      while (k < 8)
        lanes[mask][k++] = 0;
    }
  }
};

// Appends the lanes of `mask` of eight candidates from m on, packed to the front.
__attribute__((target("avx2"))) inline std::size_t packAvx2(const PackTable& table, const int* index, const float* d,
                                                            std::size_t m, int mask, int* out_index,
                                                            float* out_distance, std::size_t kept)
{
  const __m256i perm = _mm256_load_si256(reinterpret_cast<const __m256i*>(table.lanes[mask]));
  const __m256i idx = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(index + m));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(out_index + kept), _mm256_permutevar8x32_epi32(idx, perm));
  _mm256_storeu_ps(out_distance + kept, _mm256_permutevar8x32_ps(_mm256_loadu_ps(d + m), perm));
  return kept + static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(mask)));
}

// The same selection eight candidates at a time. Without FMA (target avx2 only), so that the
// distances round exactly as the generic ones.
__attribute__((target("avx2"))) std::size_t keepAvx2(const Candidates& c, float px, float py, float pz, float inner2,
                                                     float r2, float* d, int* out_index, float* out_distance,
                                                     std::size_t& inner)
{
  static const PackTable table;
  const std::size_t n = c.index.size(); // a multiple of 8
  const __m256 qx = _mm256_set1_ps(px), qy = _mm256_set1_ps(py), qz = _mm256_set1_ps(pz);
  for (std::size_t m = 0; m < n; m += 8) {
    const __m256 ex = _mm256_sub_ps(_mm256_loadu_ps(c.x.data() + m), qx);
    const __m256 ey = _mm256_sub_ps(_mm256_loadu_ps(c.y.data() + m), qy);
    const __m256 ez = _mm256_sub_ps(_mm256_loadu_ps(c.z.data() + m), qz);
    const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(ex, ex), _mm256_mul_ps(ey, ey)), _mm256_mul_ps(ez, ez));
    _mm256_storeu_ps(d + m, d2);
  }
  const __m256 in2 = _mm256_set1_ps(inner2), out2 = _mm256_set1_ps(r2);
  std::size_t kept = 0;
  for (std::size_t m = 0; m < n; m += 8)
    kept = packAvx2(table, c.index.data(), d, m,
                    _mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(d + m), in2, _CMP_LE_OQ)), out_index, out_distance,
                    kept);
  inner = kept;
  for (std::size_t m = 0; m < n; m += 8) {
    const __m256 d2 = _mm256_loadu_ps(d + m);
    const int mask =
        _mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(d2, in2, _CMP_GT_OQ), _mm256_cmp_ps(d2, out2, _CMP_LE_OQ)));
    kept = packAvx2(table, c.index.data(), d, m, mask, out_index, out_distance, kept);
  }
  return kept;
}
#endif

} // namespace

RadiusNeighbourhoods::RadiusNeighbourhoods(const std::vector<Eigen::Vector3f>& points, float radius, float inner_radius)
{
  if (!(radius > 0.0f) || !std::isfinite(radius) || !(inner_radius > 0.0f) || inner_radius > radius)
    throw std::invalid_argument("RadiusNeighbourhoods: radii must satisfy 0 < inner_radius <= radius");
  const std::size_t n = points.size();
  if (n >= static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::invalid_argument("RadiusNeighbourhoods: too many points");
  begin_.assign(n + 1, 0);
  inner_.assign(n, 0);
  if (n == 0)
    return;

  // Cell of every finite point; cells are `radius` wide, so all neighbours lie in the 27 around.
  const double inv = 1.0 / static_cast<double>(radius);
  constexpr double kLimit = 1099511627776.0; // 2^40 cells either way
  std::vector<Cell> cell(n);
  std::vector<char> finite(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = points[i];
    if (!p.allFinite())
      continue;
    const double cx = std::floor(p.x() * inv), cy = std::floor(p.y() * inv), cz = std::floor(p.z() * inv);
    if (std::abs(cx) > kLimit || std::abs(cy) > kLimit || std::abs(cz) > kLimit)
      throw std::invalid_argument("RadiusNeighbourhoods: coordinates too large for the neighbourhood radius");
    cell[i] = {static_cast<std::int64_t>(cx), static_cast<std::int64_t>(cy), static_cast<std::int64_t>(cz)};
    finite[i] = 1;
  }
  std::vector<std::uint32_t> order;
  order.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    if (finite[i])
      order.push_back(static_cast<std::uint32_t>(i));
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return cell[a] < cell[b]; });
  std::size_t cells = 0;
  for (std::size_t k = 0; k < order.size(); ++k)
    cells += (k == 0 || !(cell[order[k]] == cell[order[k - 1]])) ? 1 : 0;
  CellTable table(cells);
  std::vector<Eigen::Vector3f> sorted(order.size());
  for (std::size_t k = 0; k < order.size();) {
    std::size_t e = k;
    while (e < order.size() && cell[order[e]] == cell[order[k]])
      ++e;
    table.insert(cell[order[k]], static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(e));
    k = e;
  }
  for (std::size_t k = 0; k < order.size(); ++k)
    sorted[k] = points[order[k]];

  // Queries go cell by cell: the points of one cell share the 27 cells around it, so those are
  // gathered once into flat arrays and every query scans them in SIMD lanes, packing the kept ones
  // (the scan order is the same as one hash lookup per query and cell would give).
  std::vector<std::uint32_t> cell_first;
  cell_first.reserve(cells + 1);
  for (std::size_t k = 0; k < order.size(); ++k)
    if (k == 0 || !(cell[order[k]] == cell[order[k - 1]]))
      cell_first.push_back(static_cast<std::uint32_t>(k));
  cell_first.push_back(static_cast<std::uint32_t>(order.size()));

#ifdef PCL_DGR_RADIUS_AVX2
  const KeepFunction keep = pcl_dgr::detail::cpuHasAvx2Fma() ? keepAvx2 : keepGeneric;
#else
  const KeepFunction keep = keepGeneric;
#endif
  const float r2 = radius * radius, inner2 = inner_radius * inner_radius;
  std::vector<std::vector<int>> cell_index(cells);
  std::vector<std::vector<float>> cell_distance(cells);
  std::vector<std::uint32_t> local_begin(order.size(), 0); // where a query's list starts in its cell's output
  std::vector<std::uint64_t> count(n, 0);
#pragma omp parallel
  {
    Candidates candidates;
    std::vector<float> d2, sd;
    std::vector<int> si;
#pragma omp for schedule(dynamic, 4)
    for (std::int64_t c = 0; c < static_cast<std::int64_t>(cells); ++c) {
      const std::uint32_t q_begin = cell_first[static_cast<std::size_t>(c)];
      const std::uint32_t q_end = cell_first[static_cast<std::size_t>(c) + 1];
      const Cell home = cell[order[q_begin]];
      candidates.clear();
      for (std::int64_t dx = -1; dx <= 1; ++dx)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
          for (std::int64_t dz = -1; dz <= 1; ++dz) {
            const CellTable::Slot* s = table.find({home.x + dx, home.y + dy, home.z + dz});
            if (!s)
              continue;
            for (std::uint32_t k = s->begin; k < s->end; ++k)
              candidates.push(sorted[k], static_cast<int>(order[k]));
          }
      const std::size_t m_count = candidates.pad();
      d2.resize(candidates.index.size());
      si.resize(candidates.index.size() + 8);
      sd.resize(candidates.index.size() + 8);
      auto& out_index = cell_index[static_cast<std::size_t>(c)];
      auto& out_distance = cell_distance[static_cast<std::size_t>(c)];
      out_index.reserve(m_count);
      out_distance.reserve(m_count);
      for (std::uint32_t q = q_begin; q < q_end; ++q) {
        std::size_t inner = 0;
        const std::size_t kept = keep(candidates, sorted[q].x(), sorted[q].y(), sorted[q].z(), inner2, r2, d2.data(),
                                      si.data(), sd.data(), inner);
        const std::size_t start = out_index.size();
        out_index.insert(out_index.end(), si.begin(), si.begin() + static_cast<std::ptrdiff_t>(kept));
        out_distance.insert(out_distance.end(), sd.begin(), sd.begin() + static_cast<std::ptrdiff_t>(kept));
        const std::size_t i = order[q];
        inner_[i] = static_cast<int>(inner);
        count[i] = kept;
        local_begin[q] = static_cast<std::uint32_t>(start);
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    begin_[i + 1] = begin_[i] + count[i];
  index_.resize(begin_[n]);
  squared_distance_.resize(begin_[n]);
#pragma omp parallel for schedule(dynamic, 4)
  for (std::int64_t c = 0; c < static_cast<std::int64_t>(cells); ++c) {
    const auto& src_index = cell_index[static_cast<std::size_t>(c)];
    const auto& src_distance = cell_distance[static_cast<std::size_t>(c)];
    for (std::uint32_t q = cell_first[static_cast<std::size_t>(c)]; q < cell_first[static_cast<std::size_t>(c) + 1];
         ++q) {
      const std::size_t i = order[q];
      std::copy_n(src_index.begin() + local_begin[q], count[i],
                  index_.begin() + static_cast<std::ptrdiff_t>(begin_[i]));
      std::copy_n(src_distance.begin() + local_begin[q], count[i],
                  squared_distance_.begin() + static_cast<std::ptrdiff_t>(begin_[i]));
    }
  }
}

} // namespace frontend
} // namespace pcl_dgr
