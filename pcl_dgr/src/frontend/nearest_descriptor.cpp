#include <pcl_dgr/frontend/nearest_descriptor.h>

#include "cpu_features.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define PCL_DGR_X86 1
#endif

namespace pcl_dgr {
namespace frontend {

namespace {

constexpr int kLanes = 8;   // columns of B per vector
constexpr int kColumns = 16; // columns of B per step: two vectors
// Rows of A per block. 6 rows x 2 vectors = 12 independent FMA chains (enough to hide the FMA
// latency on two ports), plus 2 column vectors and a broadcast: 15 of the 16 AVX2 registers.
constexpr int kRows = 6;

// B transposed to k-major with columns padded to a multiple of kLanes; padded columns get an
// infinite norm so that they never win.
struct Transposed {
  std::vector<float> bt, norm;
  std::int64_t cols = 0;
};

Transposed transpose(const float* B, std::int64_t nb, int dims)
{
  Transposed t;
  t.cols = (nb + kColumns - 1) / kColumns * kColumns;
  t.bt.assign(static_cast<size_t>(dims * t.cols), 0.0f);
  t.norm.assign(static_cast<size_t>(t.cols), std::numeric_limits<float>::infinity());
  for (std::int64_t j = 0; j < nb; ++j) {
    float s = 0.0f;
    for (int k = 0; k < dims; ++k) {
      const float v = B[j * dims + k];
      t.bt[static_cast<size_t>(k * t.cols + j)] = v;
      s += v * v;
    }
    t.norm[static_cast<size_t>(j)] = s;
  }
  return t;
}

void blockGeneric(const float* A, int rows, int dims, const Transposed& t, int* out)
{
  float best[kRows];
  int best_j[kRows];
  for (int r = 0; r < rows; ++r) {
    best[r] = std::numeric_limits<float>::infinity();
    best_j[r] = -1;
  }
  float acc[kRows][kLanes];
  for (std::int64_t j0 = 0; j0 < t.cols; j0 += kLanes) {
    std::memset(acc, 0, sizeof(acc));
    for (int k = 0; k < dims; ++k) {
      const float* b = &t.bt[static_cast<size_t>(k * t.cols + j0)];
      for (int r = 0; r < rows; ++r) {
        const float a = A[r * dims + k];
        for (int l = 0; l < kLanes; ++l)
          acc[r][l] += a * b[l];
      }
    }
    for (int r = 0; r < rows; ++r)
      for (int l = 0; l < kLanes; ++l) {
        const float d = t.norm[static_cast<size_t>(j0 + l)] - 2.0f * acc[r][l];
        if (d < best[r]) {
          best[r] = d;
          best_j[r] = static_cast<int>(j0 + l);
        }
      }
  }
  for (int r = 0; r < rows; ++r)
    out[r] = best_j[r];
}

#ifdef PCL_DGR_X86
__attribute__((target("avx2,fma"))) void blockAvx2(const float* A, int rows, int dims, const Transposed& t, int* out)
{
  // Per row and lane: best distance and column so far, for the two column vectors of a step.
  // Summation over k runs in order for every (row, column), so the result does not depend on the
  // blocking (and equals the generic kernel's up to FMA rounding).
  __m256 best[kRows][2];
  __m256i best_j[kRows][2];
  for (int r = 0; r < kRows; ++r)
    for (int h = 0; h < 2; ++h) {
      best[r][h] = _mm256_set1_ps(std::numeric_limits<float>::infinity());
      best_j[r][h] = _mm256_set1_epi32(-1);
    }
  const float* row[kRows];
  for (int r = 0; r < kRows; ++r)
    row[r] = A + (r < rows ? r : 0) * dims;
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (std::int64_t j0 = 0; j0 < t.cols; j0 += kColumns) {
    __m256 acc[kRows][2];
    for (int r = 0; r < kRows; ++r)
      acc[r][0] = acc[r][1] = _mm256_setzero_ps();
    const float* b = &t.bt[static_cast<size_t>(j0)];
    for (int k = 0; k < dims; ++k, b += t.cols) {
      const __m256 b0 = _mm256_loadu_ps(b);
      const __m256 b1 = _mm256_loadu_ps(b + kLanes);
      for (int r = 0; r < kRows; ++r) {
        const __m256 a = _mm256_broadcast_ss(row[r] + k);
        acc[r][0] = _mm256_fmadd_ps(a, b0, acc[r][0]);
        acc[r][1] = _mm256_fmadd_ps(a, b1, acc[r][1]);
      }
    }
    for (int h = 0; h < 2; ++h) {
      const __m256 norm = _mm256_loadu_ps(&t.norm[static_cast<size_t>(j0 + h * kLanes)]);
      const __m256i j = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(j0 + h * kLanes)), lane);
      for (int r = 0; r < kRows; ++r) {
        const __m256 d = _mm256_fnmadd_ps(_mm256_set1_ps(2.0f), acc[r][h], norm);
        // Strictly smaller only: each lane keeps its earliest column on ties.
        const __m256 better = _mm256_cmp_ps(d, best[r][h], _CMP_LT_OQ);
        best[r][h] = _mm256_blendv_ps(best[r][h], d, better);
        best_j[r][h] = _mm256_blendv_epi8(best_j[r][h], j, _mm256_castps_si256(better));
      }
    }
  }
  for (int r = 0; r < rows; ++r) {
    alignas(32) float v[2 * kLanes];
    alignas(32) int idx[2 * kLanes];
    for (int h = 0; h < 2; ++h) {
      _mm256_store_ps(v + h * kLanes, best[r][h]);
      _mm256_store_si256(reinterpret_cast<__m256i*>(idx + h * kLanes), best_j[r][h]);
    }
    float bv = std::numeric_limits<float>::infinity();
    int bj = -1;
    for (int l = 0; l < 2 * kLanes; ++l)
      if (idx[l] >= 0 && (v[l] < bv || (v[l] == bv && idx[l] < bj))) {
        bv = v[l];
        bj = idx[l];
      }
    out[r] = bj;
  }
}
#endif

} // namespace

const char* nearestDescriptorIsa() { return detail::cpuHasAvx2Fma() ? "avx2+fma" : "generic"; }

void nearestDescriptorRows(const float* A, std::int64_t na, const float* B, std::int64_t nb, int dims, int* nearest,
                           bool allow_simd)
{
  if (na <= 0)
    return;
  if (nb <= 0 || dims <= 0) {
    std::fill(nearest, nearest + na, -1);
    return;
  }
  const Transposed t = transpose(B, nb, dims);
  const bool avx2 = allow_simd && detail::cpuHasAvx2Fma();
  const std::int64_t blocks = (na + kRows - 1) / kRows;
#pragma omp parallel for schedule(dynamic, 8)
  for (std::int64_t blk = 0; blk < blocks; ++blk) {
    const std::int64_t r0 = blk * kRows;
    const int rows = static_cast<int>(std::min<std::int64_t>(kRows, na - r0));
#ifdef PCL_DGR_X86
    if (avx2) {
      blockAvx2(A + r0 * dims, rows, dims, t, nearest + r0);
      continue;
    }
#endif
    (void)avx2;
    blockGeneric(A + r0 * dims, rows, dims, t, nearest + r0);
  }
}

} // namespace frontend
} // namespace pcl_dgr
