#include <pcl_dgr/frontend/nearest_descriptor.h>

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
constexpr int kRows = 4;    // rows of A per block: 4 accumulators x 8 lanes stay in registers

// B transposed to k-major with columns padded to a multiple of kLanes; padded columns get an
// infinite norm so that they never win.
struct Transposed {
  std::vector<float> bt, norm;
  std::int64_t cols = 0;
};

Transposed transpose(const float* B, std::int64_t nb, int dims)
{
  Transposed t;
  t.cols = (nb + kLanes - 1) / kLanes * kLanes;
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
  __m256 best[kRows];
  __m256i best_j[kRows];
  for (int r = 0; r < kRows; ++r) {
    best[r] = _mm256_set1_ps(std::numeric_limits<float>::infinity());
    best_j[r] = _mm256_set1_epi32(-1);
  }
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (std::int64_t j0 = 0; j0 < t.cols; j0 += kLanes) {
    __m256 acc[kRows];
    for (int r = 0; r < kRows; ++r)
      acc[r] = _mm256_setzero_ps();
    for (int k = 0; k < dims; ++k) {
      const __m256 b = _mm256_loadu_ps(&t.bt[static_cast<size_t>(k * t.cols + j0)]);
      for (int r = 0; r < kRows; ++r)
        acc[r] = _mm256_fmadd_ps(_mm256_set1_ps(A[(r < rows ? r : 0) * dims + k]), b, acc[r]);
    }
    const __m256 norm = _mm256_loadu_ps(&t.norm[static_cast<size_t>(j0)]);
    const __m256i j = _mm256_add_epi32(_mm256_set1_epi32(static_cast<int>(j0)), lane);
    for (int r = 0; r < kRows; ++r) {
      const __m256 d = _mm256_fnmadd_ps(_mm256_set1_ps(2.0f), acc[r], norm);
      // Strictly smaller only: each lane keeps its earliest column on ties.
      const __m256 better = _mm256_cmp_ps(d, best[r], _CMP_LT_OQ);
      best[r] = _mm256_blendv_ps(best[r], d, better);
      best_j[r] = _mm256_blendv_epi8(best_j[r], j, _mm256_castps_si256(better));
    }
  }
  for (int r = 0; r < rows; ++r) {
    alignas(32) float v[kLanes];
    alignas(32) int idx[kLanes];
    _mm256_store_ps(v, best[r]);
    _mm256_store_si256(reinterpret_cast<__m256i*>(idx), best_j[r]);
    float bv = std::numeric_limits<float>::infinity();
    int bj = -1;
    for (int l = 0; l < kLanes; ++l)
      if (idx[l] >= 0 && (v[l] < bv || (v[l] == bv && idx[l] < bj))) {
        bv = v[l];
        bj = idx[l];
      }
    out[r] = bj;
  }
}

bool haveAvx2()
{
  static const bool ok = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return ok;
}
#else
bool haveAvx2() { return false; }
#endif

} // namespace

const char* nearestDescriptorIsa() { return haveAvx2() ? "avx2+fma" : "generic"; }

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
  const bool avx2 = allow_simd && haveAvx2();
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
