#include <pcl_dgr/frontend/nearest_descriptor.h>

#include "../cpu_features.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define PCL_DGR_X86 1
#endif

namespace pcl_dgr {
namespace frontend {

namespace {

constexpr int kLanes = 8;    // columns of B per vector
constexpr int kColumns = 16; // columns of B per block: two vectors
// Rows of A per block. 6 rows x 2 vectors = 12 independent FMA chains (enough to hide the FMA
// latency on two ports), plus 2 column vectors and a broadcast: 15 of the 16 AVX2 registers.
constexpr int kRows = 6;

// B's columns sorted by their projection on the descriptors' first principal axis, in blocks of
// 16 stored one after another, each k-major (a block's 33 x 16 floats contiguous: a row block
// reads a window of blocks, not a strided slice of every dimension); padded columns have an
// infinite norm and never win.
struct Columns {
  std::vector<float> bt, norm;
  std::vector<int> index;         // input row of each sorted column (INT_MAX for padding)
  std::vector<double> projection; // sorted, ascending (padding repeats the last)
  std::int64_t cols = 0, blocks = 0;
};

// Principal axis of B (power iteration on a fixed subsample, in double): distances along it bound
// the full distances from below, and on FPFH it carries about 80 % of the variance.
std::vector<double> principalAxis(const float* B, std::int64_t nb, int dims)
{
  const std::int64_t step = std::max<std::int64_t>(1, nb / 1024);
  std::vector<double> mean(static_cast<std::size_t>(dims), 0.0), v(static_cast<std::size_t>(dims), 1.0), next;
  std::vector<std::int64_t> sample;
  for (std::int64_t j = 0; j < nb; j += step)
    if (std::all_of(B + j * dims, B + (j + 1) * dims, [](float x) { return std::isfinite(x); }))
      sample.push_back(j);
  for (const std::int64_t j : sample)
    for (int k = 0; k < dims; ++k)
      mean[static_cast<std::size_t>(k)] += B[j * dims + k];
  for (double& m : mean)
    m /= static_cast<double>(std::max<std::size_t>(1, sample.size()));
  for (int iteration = 0; iteration < 12; ++iteration) {
    next.assign(static_cast<std::size_t>(dims), 0.0);
    for (const std::int64_t j : sample) {
      double dot = 0.0;
      for (int k = 0; k < dims; ++k)
        dot += (B[j * dims + k] - mean[static_cast<std::size_t>(k)]) * v[static_cast<std::size_t>(k)];
      for (int k = 0; k < dims; ++k)
        next[static_cast<std::size_t>(k)] += (B[j * dims + k] - mean[static_cast<std::size_t>(k)]) * dot;
    }
    double norm = 0.0;
    for (double x : next)
      norm += x * x;
    if (!(norm > 0.0) || !std::isfinite(norm))
      break; // all rows alike: keep the last axis (any unit vector gives a valid bound)
    norm = std::sqrt(norm);
    for (int k = 0; k < dims; ++k)
      v[static_cast<std::size_t>(k)] = next[static_cast<std::size_t>(k)] / norm;
  }
  double norm = 0.0;
  for (double x : v)
    norm += x * x;
  for (double& x : v)
    x /= std::sqrt(norm);
  return v;
}

// A row with a non-finite value scores NaN against every other, so it can never be the answer
// (nor find one); +inf sorts it last and keeps the sort's ordering strict.
double project(const float* row, const std::vector<double>& axis)
{
  double q = 0.0;
  for (std::size_t k = 0; k < axis.size(); ++k)
    q += row[k] * axis[k];
  return std::isfinite(q) ? q : std::numeric_limits<double>::infinity();
}

Columns sortedColumns(const float* B, std::int64_t nb, int dims, const std::vector<double>& axis)
{
  Columns c;
  c.blocks = (nb + kColumns - 1) / kColumns;
  c.cols = c.blocks * kColumns;
  std::vector<std::pair<double, int>> order(static_cast<std::size_t>(nb));
  for (std::int64_t j = 0; j < nb; ++j)
    order[static_cast<std::size_t>(j)] = {project(B + j * dims, axis), static_cast<int>(j)};
  std::sort(order.begin(), order.end());
  c.bt.assign(static_cast<std::size_t>(dims * c.cols), 0.0f);
  c.norm.assign(static_cast<std::size_t>(c.cols), std::numeric_limits<float>::infinity());
  c.index.assign(static_cast<std::size_t>(c.cols), std::numeric_limits<int>::max());
  c.projection.assign(static_cast<std::size_t>(c.cols), order.back().first);
  for (std::int64_t s = 0; s < nb; ++s) {
    const int j = order[static_cast<std::size_t>(s)].second;
    float norm = 0.0f;
    for (int k = 0; k < dims; ++k) {
      const float v = B[static_cast<std::int64_t>(j) * dims + k];
      c.bt[static_cast<std::size_t>(((s / kColumns) * dims + k) * kColumns + s % kColumns)] = v;
      norm += v * v;
    }
    c.norm[static_cast<std::size_t>(s)] = norm;
    c.index[static_cast<std::size_t>(s)] = j;
    c.projection[static_cast<std::size_t>(s)] = order[static_cast<std::size_t>(s)].first;
  }
  return c;
}

// Per row and lane: the best score |b|^2 - 2 a.b so far and its column's input index. A lane
// takes a column when it scores lower, or the same with a lower input index, so that ties go to
// the lowest index whatever the order the blocks are visited in.
struct Best {
  alignas(32) float score[kRows][kColumns];
  alignas(32) int index[kRows][kColumns];
  Best()
  {
    for (int r = 0; r < kRows; ++r)
      for (int l = 0; l < kColumns; ++l) {
        score[r][l] = std::numeric_limits<float>::infinity();
        index[r][l] = std::numeric_limits<int>::max();
      }
  }
  float rowMin(int r) const { return *std::min_element(score[r], score[r] + kColumns); }
  int rowArgmin(int r) const
  {
    float bv = std::numeric_limits<float>::infinity();
    int bj = std::numeric_limits<int>::max();
    for (int l = 0; l < kColumns; ++l)
      if (score[r][l] < bv || (score[r][l] == bv && index[r][l] < bj)) {
        bv = score[r][l];
        bj = index[r][l];
      }
    return bj == std::numeric_limits<int>::max() ? -1 : bj;
  }
};

using BlockFunction = void (*)(const float* const* rows, int dims, const Columns& c, std::int64_t block, Best& best);

void blockGeneric(const float* const* rows, int dims, const Columns& c, std::int64_t block, Best& best)
{
  const std::int64_t j0 = block * kColumns;
  for (int r = 0; r < kRows; ++r) {
    float acc[kColumns] = {};
    for (int k = 0; k < dims; ++k) {
      const float a = rows[r][k];
      const float* b = &c.bt[static_cast<std::size_t>((block * dims + k) * kColumns)];
      for (int l = 0; l < kColumns; ++l)
        acc[l] += a * b[l];
    }
    for (int l = 0; l < kColumns; ++l) {
      const float d = c.norm[static_cast<std::size_t>(j0 + l)] - 2.0f * acc[l];
      const int j = c.index[static_cast<std::size_t>(j0 + l)];
      if (d < best.score[r][l] || (d == best.score[r][l] && j < best.index[r][l])) {
        best.score[r][l] = d;
        best.index[r][l] = j;
      }
    }
  }
}

#ifdef PCL_DGR_X86
__attribute__((target("avx2,fma"))) inline void updateBestAvx2(__m256 d, __m256i j, float* score, int* index)
{
  const __m256 old = _mm256_load_ps(score);
  const __m256i old_j = _mm256_load_si256(reinterpret_cast<const __m256i*>(index));
  const __m256 tie =
      _mm256_and_ps(_mm256_cmp_ps(d, old, _CMP_EQ_OQ), _mm256_castsi256_ps(_mm256_cmpgt_epi32(old_j, j)));
  const __m256 better = _mm256_or_ps(_mm256_cmp_ps(d, old, _CMP_LT_OQ), tie);
  _mm256_store_ps(score, _mm256_blendv_ps(old, d, better));
  _mm256_store_si256(reinterpret_cast<__m256i*>(index), _mm256_blendv_epi8(old_j, j, _mm256_castps_si256(better)));
}

__attribute__((target("avx2,fma"))) void blockAvx2(const float* const* rows, int dims, const Columns& c,
                                                   std::int64_t block, Best& best)
{
  // Summation over k runs in order for every (row, column), so a score does not depend on the
  // blocking (and equals the generic kernel's up to FMA rounding).
  const std::int64_t j0 = block * kColumns;
  // Twelve named accumulators: as an array GCC kept a copy in memory, storing all of them on every k.
  __m256 a00 = _mm256_setzero_ps(), a01 = a00, a10 = a00, a11 = a00, a20 = a00, a21 = a00, a30 = a00, a31 = a00,
         a40 = a00, a41 = a00, a50 = a00, a51 = a00;
  const float *r0 = rows[0], *r1 = rows[1], *r2 = rows[2], *r3 = rows[3], *r4 = rows[4], *r5 = rows[5];
  const float* b = &c.bt[static_cast<std::size_t>(block * dims * kColumns)];
  for (int k = 0; k < dims; ++k, b += kColumns) {
    const __m256 b0 = _mm256_loadu_ps(b);
    const __m256 b1 = _mm256_loadu_ps(b + kLanes);
    __m256 a = _mm256_broadcast_ss(r0 + k);
    a00 = _mm256_fmadd_ps(a, b0, a00);
    a01 = _mm256_fmadd_ps(a, b1, a01);
    a = _mm256_broadcast_ss(r1 + k);
    a10 = _mm256_fmadd_ps(a, b0, a10);
    a11 = _mm256_fmadd_ps(a, b1, a11);
    a = _mm256_broadcast_ss(r2 + k);
    a20 = _mm256_fmadd_ps(a, b0, a20);
    a21 = _mm256_fmadd_ps(a, b1, a21);
    a = _mm256_broadcast_ss(r3 + k);
    a30 = _mm256_fmadd_ps(a, b0, a30);
    a31 = _mm256_fmadd_ps(a, b1, a31);
    a = _mm256_broadcast_ss(r4 + k);
    a40 = _mm256_fmadd_ps(a, b0, a40);
    a41 = _mm256_fmadd_ps(a, b1, a41);
    a = _mm256_broadcast_ss(r5 + k);
    a50 = _mm256_fmadd_ps(a, b0, a50);
    a51 = _mm256_fmadd_ps(a, b1, a51);
  }
  const __m256 acc[kRows][2] = {{a00, a01}, {a10, a11}, {a20, a21}, {a30, a31}, {a40, a41}, {a50, a51}};
  const __m256 norm0 = _mm256_loadu_ps(&c.norm[static_cast<std::size_t>(j0)]);
  const __m256 norm1 = _mm256_loadu_ps(&c.norm[static_cast<std::size_t>(j0 + kLanes)]);
  const __m256i j_0 = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(&c.index[static_cast<std::size_t>(j0)]));
  const __m256i j_1 =
      _mm256_loadu_si256(reinterpret_cast<const __m256i*>(&c.index[static_cast<std::size_t>(j0 + kLanes)]));
  for (int r = 0; r < kRows; ++r) {
    updateBestAvx2(_mm256_fnmadd_ps(_mm256_set1_ps(2.0f), acc[r][0], norm0), j_0, best.score[r], best.index[r]);
    updateBestAvx2(_mm256_fnmadd_ps(_mm256_set1_ps(2.0f), acc[r][1], norm1), j_1, best.score[r] + kLanes,
                   best.index[r] + kLanes);
  }
}
#endif

// One block of A's rows (sorted by projection too, so that they lie close together on the axis):
// column blocks are visited outward from the rows' place on the axis, and each direction stops
// at the first block whose nearest projection is, for every row, farther than the row's best
// distance: |q_a - q_b| <= |a - b| for every column beyond it as well.
void searchRowBlock(const float* const* rows, int n_rows, const double* q, const double* norm2, int dims,
                    const Columns& c, BlockFunction block, bool prune, int* out)
{
  Best best;
  double centre = 0.0;
  for (int r = 0; r < n_rows; ++r)
    centre += q[r];
  centre /= n_rows;
  const std::int64_t first = std::min<std::int64_t>(
      c.blocks - 1,
      (std::lower_bound(c.projection.begin(), c.projection.end(), centre) - c.projection.begin()) / kColumns);
  block(rows, dims, c, first, best);
  // Scores are |b|^2 - 2 a.b in float; the bound compares squared distances, with a margin far
  // above the rounding of either side.
  auto beyond = [&](double edge, bool above) {
    for (int r = 0; r < n_rows; ++r) {
      const double gap = above ? edge - q[r] : q[r] - edge;
      const double distance2 = static_cast<double>(best.rowMin(r)) + norm2[r];
      if (!(gap > 0.0 && gap * gap > distance2 + 1e-4 * (norm2[r] + distance2) + 1e-3))
        return false;
    }
    return true;
  };
  std::int64_t up = first + 1, down = first - 1;
  bool go_up = up < c.blocks, go_down = down >= 0;
  while (go_up || go_down) {
    if (go_up) {
      if (prune && beyond(c.projection[static_cast<std::size_t>(up * kColumns)], true)) {
        go_up = false;
      } else {
        block(rows, dims, c, up, best);
        go_up = ++up < c.blocks;
      }
    }
    if (go_down) {
      if (prune && beyond(c.projection[static_cast<std::size_t>(down * kColumns + kColumns - 1)], false)) {
        go_down = false;
      } else {
        block(rows, dims, c, down, best);
        go_down = --down >= 0;
      }
    }
  }
  for (int r = 0; r < n_rows; ++r)
    out[r] = best.rowArgmin(r);
}

} // namespace

const char* nearestDescriptorIsa() { return pcl_dgr::detail::cpuHasAvx2Fma() ? "avx2+fma" : "generic"; }

void nearestDescriptorRows(const float* A, std::int64_t na, const float* B, std::int64_t nb, int dims, int* nearest,
                           bool allow_simd, bool prune)
{
  if (na <= 0)
    return;
  if (nb <= 0 || dims <= 0) {
    std::fill(nearest, nearest + na, -1);
    return;
  }
  const std::vector<double> axis = principalAxis(B, nb, dims);
  const Columns c = sortedColumns(B, nb, dims, axis);
  std::vector<std::pair<double, int>> rows(static_cast<std::size_t>(na));
  std::vector<double> norm2(static_cast<std::size_t>(na));
  for (std::int64_t i = 0; i < na; ++i) {
    rows[static_cast<std::size_t>(i)] = {project(A + i * dims, axis), static_cast<int>(i)};
    double n2 = 0.0;
    for (int k = 0; k < dims; ++k)
      n2 += static_cast<double>(A[i * dims + k]) * A[i * dims + k];
    norm2[static_cast<std::size_t>(i)] = n2;
  }
  std::sort(rows.begin(), rows.end());
#ifdef PCL_DGR_X86
  const BlockFunction block = allow_simd && pcl_dgr::detail::cpuHasAvx2Fma() ? blockAvx2 : blockGeneric;
#else
  (void)allow_simd;
  const BlockFunction block = blockGeneric;
#endif
  const std::int64_t blocks = (na + kRows - 1) / kRows;
#pragma omp parallel for schedule(dynamic, 8)
  for (std::int64_t blk = 0; blk < blocks; ++blk) {
    const std::int64_t r0 = blk * kRows;
    const int n_rows = static_cast<int>(std::min<std::int64_t>(kRows, na - r0));
    const float* row[kRows];
    double q[kRows], n2[kRows];
    int out[kRows];
    for (int r = 0; r < kRows; ++r) {
      const int i = rows[static_cast<std::size_t>(r0 + std::min(r, n_rows - 1))].second; // padding repeats a row
      row[r] = A + static_cast<std::int64_t>(i) * dims;
      q[r] = rows[static_cast<std::size_t>(r0 + std::min(r, n_rows - 1))].first;
      n2[r] = norm2[static_cast<std::size_t>(i)];
    }
    searchRowBlock(row, n_rows, q, n2, dims, c, block, prune, out);
    for (int r = 0; r < n_rows; ++r)
      nearest[rows[static_cast<std::size_t>(r0 + r)].second] = out[r];
  }
}

} // namespace frontend
} // namespace pcl_dgr
