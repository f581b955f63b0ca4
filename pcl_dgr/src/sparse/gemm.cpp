// Convolution kernels: generic C++ and AVX2+FMA (function-level target attribute, run-time dispatch).
//
// Why a hand-written kernel rather than Eigen's GEMM: per kernel offset the batches are small
// (often a handful of rows) and gathered by index; a fused gather-GEMM-scatter avoids packing and
// copying, and keeps per-row arithmetic independent of batch size (determinism across threads).
#include <pcl_dgr/sparse/gemm.h>

#include "../cpu_features.h"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define PCL_DGR_SPARSE_HAVE_AVX2_PATH 1
#include <immintrin.h>
#endif

namespace pcl_dgr {
namespace sparse {
namespace {

inline int64_t rowOf(const int32_t* idx, int64_t p) { return idx ? static_cast<int64_t>(idx[p]) : p; }

void ggsGeneric(int64_t n, const int32_t* src, const int32_t* dst, const float* X, int64_t ldx, const float* W, int cin,
                int cout, float* Y, int64_t ldy)
{
  for (int64_t p = 0; p < n; ++p) {
    const float* __restrict x = X + rowOf(src, p) * ldx;
    float* __restrict y = Y + rowOf(dst, p) * ldy;
    for (int c = 0; c < cin; ++c) {
      const float a = x[c];
      const float* __restrict w = W + static_cast<int64_t>(c) * cout;
      for (int j = 0; j < cout; ++j)
        y[j] += a * w[j];
    }
  }
}

void wgaGeneric(int64_t n, const int32_t* src, const int32_t* dst, const float* X, int64_t ldx, const float* G,
                int64_t ldg, int cin, int cout, float* dW)
{
  for (int64_t p = 0; p < n; ++p) {
    const float* __restrict x = X + rowOf(src, p) * ldx;
    const float* __restrict g = G + rowOf(dst, p) * ldg;
    for (int c = 0; c < cin; ++c) {
      const float a = x[c];
      float* __restrict w = dW + static_cast<int64_t>(c) * cout;
      for (int j = 0; j < cout; ++j)
        w[j] += a * g[j];
    }
  }
}

#ifdef PCL_DGR_SPARSE_HAVE_AVX2_PATH

// Row blocks of 4 x 16 output columns: 8 accumulators, 2 weight loads and 4 broadcasts per input
// channel. Remainder rows use the same per-row operation sequence, so a row's result is bitwise
// independent of its position in the batch.
__attribute__((target("avx2,fma"))) void ggsAvx2(int64_t n, const int32_t* src, const int32_t* dst, const float* X,
                                                 int64_t ldx, const float* W, int cin, int cout, float* Y, int64_t ldy)
{
  int j = 0;
  for (; j + 16 <= cout; j += 16) {
    int64_t p = 0;
    for (; p + 4 <= n; p += 4) {
      const float* x0 = X + rowOf(src, p) * ldx;
      const float* x1 = X + rowOf(src, p + 1) * ldx;
      const float* x2 = X + rowOf(src, p + 2) * ldx;
      const float* x3 = X + rowOf(src, p + 3) * ldx;
      float* y0 = Y + rowOf(dst, p) * ldy + j;
      float* y1 = Y + rowOf(dst, p + 1) * ldy + j;
      float* y2 = Y + rowOf(dst, p + 2) * ldy + j;
      float* y3 = Y + rowOf(dst, p + 3) * ldy + j;
      __m256 a00 = _mm256_loadu_ps(y0), a01 = _mm256_loadu_ps(y0 + 8);
      __m256 a10 = _mm256_loadu_ps(y1), a11 = _mm256_loadu_ps(y1 + 8);
      __m256 a20 = _mm256_loadu_ps(y2), a21 = _mm256_loadu_ps(y2 + 8);
      __m256 a30 = _mm256_loadu_ps(y3), a31 = _mm256_loadu_ps(y3 + 8);
      const float* w = W + j;
      for (int c = 0; c < cin; ++c, w += cout) {
        const __m256 w0 = _mm256_loadu_ps(w), w1 = _mm256_loadu_ps(w + 8);
        __m256 b = _mm256_broadcast_ss(x0 + c);
        a00 = _mm256_fmadd_ps(b, w0, a00);
        a01 = _mm256_fmadd_ps(b, w1, a01);
        b = _mm256_broadcast_ss(x1 + c);
        a10 = _mm256_fmadd_ps(b, w0, a10);
        a11 = _mm256_fmadd_ps(b, w1, a11);
        b = _mm256_broadcast_ss(x2 + c);
        a20 = _mm256_fmadd_ps(b, w0, a20);
        a21 = _mm256_fmadd_ps(b, w1, a21);
        b = _mm256_broadcast_ss(x3 + c);
        a30 = _mm256_fmadd_ps(b, w0, a30);
        a31 = _mm256_fmadd_ps(b, w1, a31);
      }
      _mm256_storeu_ps(y0, a00);
      _mm256_storeu_ps(y0 + 8, a01);
      _mm256_storeu_ps(y1, a10);
      _mm256_storeu_ps(y1 + 8, a11);
      _mm256_storeu_ps(y2, a20);
      _mm256_storeu_ps(y2 + 8, a21);
      _mm256_storeu_ps(y3, a30);
      _mm256_storeu_ps(y3 + 8, a31);
    }
    for (; p < n; ++p) {
      const float* x0 = X + rowOf(src, p) * ldx;
      float* y0 = Y + rowOf(dst, p) * ldy + j;
      __m256 a00 = _mm256_loadu_ps(y0), a01 = _mm256_loadu_ps(y0 + 8);
      const float* w = W + j;
      for (int c = 0; c < cin; ++c, w += cout) {
        const __m256 b = _mm256_broadcast_ss(x0 + c);
        a00 = _mm256_fmadd_ps(b, _mm256_loadu_ps(w), a00);
        a01 = _mm256_fmadd_ps(b, _mm256_loadu_ps(w + 8), a01);
      }
      _mm256_storeu_ps(y0, a00);
      _mm256_storeu_ps(y0 + 8, a01);
    }
  }
  for (; j + 8 <= cout; j += 8) {
    int64_t p = 0;
    for (; p + 4 <= n; p += 4) {
      const float* x0 = X + rowOf(src, p) * ldx;
      const float* x1 = X + rowOf(src, p + 1) * ldx;
      const float* x2 = X + rowOf(src, p + 2) * ldx;
      const float* x3 = X + rowOf(src, p + 3) * ldx;
      float* y0 = Y + rowOf(dst, p) * ldy + j;
      float* y1 = Y + rowOf(dst, p + 1) * ldy + j;
      float* y2 = Y + rowOf(dst, p + 2) * ldy + j;
      float* y3 = Y + rowOf(dst, p + 3) * ldy + j;
      __m256 a0 = _mm256_loadu_ps(y0), a1 = _mm256_loadu_ps(y1);
      __m256 a2 = _mm256_loadu_ps(y2), a3 = _mm256_loadu_ps(y3);
      const float* w = W + j;
      for (int c = 0; c < cin; ++c, w += cout) {
        const __m256 w0 = _mm256_loadu_ps(w);
        a0 = _mm256_fmadd_ps(_mm256_broadcast_ss(x0 + c), w0, a0);
        a1 = _mm256_fmadd_ps(_mm256_broadcast_ss(x1 + c), w0, a1);
        a2 = _mm256_fmadd_ps(_mm256_broadcast_ss(x2 + c), w0, a2);
        a3 = _mm256_fmadd_ps(_mm256_broadcast_ss(x3 + c), w0, a3);
      }
      _mm256_storeu_ps(y0, a0);
      _mm256_storeu_ps(y1, a1);
      _mm256_storeu_ps(y2, a2);
      _mm256_storeu_ps(y3, a3);
    }
    for (; p < n; ++p) {
      const float* x0 = X + rowOf(src, p) * ldx;
      float* y0 = Y + rowOf(dst, p) * ldy + j;
      __m256 a0 = _mm256_loadu_ps(y0);
      const float* w = W + j;
      for (int c = 0; c < cin; ++c, w += cout)
        a0 = _mm256_fmadd_ps(_mm256_broadcast_ss(x0 + c), _mm256_loadu_ps(w), a0);
      _mm256_storeu_ps(y0, a0);
    }
  }
  if (j < cout) {
    for (int64_t p = 0; p < n; ++p) {
      const float* x0 = X + rowOf(src, p) * ldx;
      float* y0 = Y + rowOf(dst, p) * ldy;
      for (int jj = j; jj < cout; ++jj) {
        float acc = y0[jj];
        for (int c = 0; c < cin; ++c)
          acc = std::fma(x0[c], W[static_cast<int64_t>(c) * cout + jj], acc);
        y0[jj] = acc;
      }
    }
  }
}

// dW rows in blocks of 4 x 16 columns kept in registers while the pairs stream through; pairs are
// visited in order, so every dW element sums its terms in pair order (deterministic).
__attribute__((target("avx2,fma"))) void wgaAvx2(int64_t n, const int32_t* src, const int32_t* dst, const float* X,
                                                 int64_t ldx, const float* G, int64_t ldg, int cin, int cout, float* dW)
{
  // Pairs in chunks so that the chunk's rows of X and G stay in cache across the dW blocks.
  constexpr int64_t kChunk = 128;
  for (int64_t p0 = 0; p0 < n; p0 += kChunk) {
    const int64_t p1 = p0 + kChunk < n ? p0 + kChunk : n;
    int c = 0;
    for (; c + 4 <= cin; c += 4) {
      int j = 0;
      for (; j + 16 <= cout; j += 16) {
        float* w0 = dW + static_cast<int64_t>(c) * cout + j;
        float* w1 = w0 + cout;
        float* w2 = w1 + cout;
        float* w3 = w2 + cout;
        __m256 a00 = _mm256_loadu_ps(w0), a01 = _mm256_loadu_ps(w0 + 8);
        __m256 a10 = _mm256_loadu_ps(w1), a11 = _mm256_loadu_ps(w1 + 8);
        __m256 a20 = _mm256_loadu_ps(w2), a21 = _mm256_loadu_ps(w2 + 8);
        __m256 a30 = _mm256_loadu_ps(w3), a31 = _mm256_loadu_ps(w3 + 8);
        for (int64_t p = p0; p < p1; ++p) {
          const float* x = X + rowOf(src, p) * ldx + c;
          const float* g = G + rowOf(dst, p) * ldg + j;
          const __m256 g0 = _mm256_loadu_ps(g), g1 = _mm256_loadu_ps(g + 8);
          __m256 b = _mm256_broadcast_ss(x);
          a00 = _mm256_fmadd_ps(b, g0, a00);
          a01 = _mm256_fmadd_ps(b, g1, a01);
          b = _mm256_broadcast_ss(x + 1);
          a10 = _mm256_fmadd_ps(b, g0, a10);
          a11 = _mm256_fmadd_ps(b, g1, a11);
          b = _mm256_broadcast_ss(x + 2);
          a20 = _mm256_fmadd_ps(b, g0, a20);
          a21 = _mm256_fmadd_ps(b, g1, a21);
          b = _mm256_broadcast_ss(x + 3);
          a30 = _mm256_fmadd_ps(b, g0, a30);
          a31 = _mm256_fmadd_ps(b, g1, a31);
        }
        _mm256_storeu_ps(w0, a00);
        _mm256_storeu_ps(w0 + 8, a01);
        _mm256_storeu_ps(w1, a10);
        _mm256_storeu_ps(w1 + 8, a11);
        _mm256_storeu_ps(w2, a20);
        _mm256_storeu_ps(w2 + 8, a21);
        _mm256_storeu_ps(w3, a30);
        _mm256_storeu_ps(w3 + 8, a31);
      }
      for (; j + 8 <= cout; j += 8) {
        float* w0 = dW + static_cast<int64_t>(c) * cout + j;
        __m256 a0 = _mm256_loadu_ps(w0), a1 = _mm256_loadu_ps(w0 + cout);
        __m256 a2 = _mm256_loadu_ps(w0 + 2 * cout), a3 = _mm256_loadu_ps(w0 + 3 * cout);
        for (int64_t p = p0; p < p1; ++p) {
          const float* x = X + rowOf(src, p) * ldx + c;
          const __m256 g0 = _mm256_loadu_ps(G + rowOf(dst, p) * ldg + j);
          a0 = _mm256_fmadd_ps(_mm256_broadcast_ss(x), g0, a0);
          a1 = _mm256_fmadd_ps(_mm256_broadcast_ss(x + 1), g0, a1);
          a2 = _mm256_fmadd_ps(_mm256_broadcast_ss(x + 2), g0, a2);
          a3 = _mm256_fmadd_ps(_mm256_broadcast_ss(x + 3), g0, a3);
        }
        _mm256_storeu_ps(w0, a0);
        _mm256_storeu_ps(w0 + cout, a1);
        _mm256_storeu_ps(w0 + 2 * cout, a2);
        _mm256_storeu_ps(w0 + 3 * cout, a3);
      }
      for (; j < cout; ++j) {
        for (int r = 0; r < 4; ++r) {
          float acc = dW[static_cast<int64_t>(c + r) * cout + j];
          for (int64_t p = p0; p < p1; ++p)
            acc = std::fma(X[rowOf(src, p) * ldx + c + r], G[rowOf(dst, p) * ldg + j], acc);
          dW[static_cast<int64_t>(c + r) * cout + j] = acc;
        }
      }
    }
    for (; c < cin; ++c) {
      int j = 0;
      for (; j + 8 <= cout; j += 8) {
        float* w0 = dW + static_cast<int64_t>(c) * cout + j;
        __m256 a0 = _mm256_loadu_ps(w0);
        for (int64_t p = p0; p < p1; ++p)
          a0 = _mm256_fmadd_ps(_mm256_broadcast_ss(X + rowOf(src, p) * ldx + c),
                               _mm256_loadu_ps(G + rowOf(dst, p) * ldg + j), a0);
        _mm256_storeu_ps(w0, a0);
      }
      for (; j < cout; ++j) {
        float acc = dW[static_cast<int64_t>(c) * cout + j];
        for (int64_t p = p0; p < p1; ++p)
          acc = std::fma(X[rowOf(src, p) * ldx + c], G[rowOf(dst, p) * ldg + j], acc);
        dW[static_cast<int64_t>(c) * cout + j] = acc;
      }
    }
  }
}

// AVX-512: the AVX2 kernel's structure, twice as wide (4 rows x 32 columns of accumulators), with
// masked loads and stores for the last columns instead of a scalar tail.
__attribute__((target("avx512f"))) void ggsAvx512(int64_t n, const int32_t* src, const int32_t* dst, const float* X,
                                                  int64_t ldx, const float* W, int cin, int cout, float* Y, int64_t ldy)
{
  int j = 0;
  for (; j + 32 <= cout; j += 32) {
    int64_t p = 0;
    for (; p + 4 <= n; p += 4) {
      const float* x0 = X + rowOf(src, p) * ldx;
      const float* x1 = X + rowOf(src, p + 1) * ldx;
      const float* x2 = X + rowOf(src, p + 2) * ldx;
      const float* x3 = X + rowOf(src, p + 3) * ldx;
      float* y0 = Y + rowOf(dst, p) * ldy + j;
      float* y1 = Y + rowOf(dst, p + 1) * ldy + j;
      float* y2 = Y + rowOf(dst, p + 2) * ldy + j;
      float* y3 = Y + rowOf(dst, p + 3) * ldy + j;
      __m512 a00 = _mm512_loadu_ps(y0), a01 = _mm512_loadu_ps(y0 + 16);
      __m512 a10 = _mm512_loadu_ps(y1), a11 = _mm512_loadu_ps(y1 + 16);
      __m512 a20 = _mm512_loadu_ps(y2), a21 = _mm512_loadu_ps(y2 + 16);
      __m512 a30 = _mm512_loadu_ps(y3), a31 = _mm512_loadu_ps(y3 + 16);
      const float* w = W + j;
      for (int c = 0; c < cin; ++c, w += cout) {
        const __m512 w0 = _mm512_loadu_ps(w), w1 = _mm512_loadu_ps(w + 16);
        __m512 b = _mm512_set1_ps(x0[c]);
        a00 = _mm512_fmadd_ps(b, w0, a00);
        a01 = _mm512_fmadd_ps(b, w1, a01);
        b = _mm512_set1_ps(x1[c]);
        a10 = _mm512_fmadd_ps(b, w0, a10);
        a11 = _mm512_fmadd_ps(b, w1, a11);
        b = _mm512_set1_ps(x2[c]);
        a20 = _mm512_fmadd_ps(b, w0, a20);
        a21 = _mm512_fmadd_ps(b, w1, a21);
        b = _mm512_set1_ps(x3[c]);
        a30 = _mm512_fmadd_ps(b, w0, a30);
        a31 = _mm512_fmadd_ps(b, w1, a31);
      }
      _mm512_storeu_ps(y0, a00);
      _mm512_storeu_ps(y0 + 16, a01);
      _mm512_storeu_ps(y1, a10);
      _mm512_storeu_ps(y1 + 16, a11);
      _mm512_storeu_ps(y2, a20);
      _mm512_storeu_ps(y2 + 16, a21);
      _mm512_storeu_ps(y3, a30);
      _mm512_storeu_ps(y3 + 16, a31);
    }
    for (; p < n; ++p) {
      const float* x0 = X + rowOf(src, p) * ldx;
      float* y0 = Y + rowOf(dst, p) * ldy + j;
      __m512 a00 = _mm512_loadu_ps(y0), a01 = _mm512_loadu_ps(y0 + 16);
      const float* w = W + j;
      for (int c = 0; c < cin; ++c, w += cout) {
        const __m512 b = _mm512_set1_ps(x0[c]);
        a00 = _mm512_fmadd_ps(b, _mm512_loadu_ps(w), a00);
        a01 = _mm512_fmadd_ps(b, _mm512_loadu_ps(w + 16), a01);
      }
      _mm512_storeu_ps(y0, a00);
      _mm512_storeu_ps(y0 + 16, a01);
    }
  }
  for (; j < cout; j += 16) {
    const __mmask16 mask =
        cout - j >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << (cout - j)) - 1u);
    int64_t p = 0;
    for (; p + 4 <= n; p += 4) {
      const float* x0 = X + rowOf(src, p) * ldx;
      const float* x1 = X + rowOf(src, p + 1) * ldx;
      const float* x2 = X + rowOf(src, p + 2) * ldx;
      const float* x3 = X + rowOf(src, p + 3) * ldx;
      float* y0 = Y + rowOf(dst, p) * ldy + j;
      float* y1 = Y + rowOf(dst, p + 1) * ldy + j;
      float* y2 = Y + rowOf(dst, p + 2) * ldy + j;
      float* y3 = Y + rowOf(dst, p + 3) * ldy + j;
      __m512 a0 = _mm512_maskz_loadu_ps(mask, y0), a1 = _mm512_maskz_loadu_ps(mask, y1);
      __m512 a2 = _mm512_maskz_loadu_ps(mask, y2), a3 = _mm512_maskz_loadu_ps(mask, y3);
      const float* w = W + j;
      for (int c = 0; c < cin; ++c, w += cout) {
        const __m512 w0 = _mm512_maskz_loadu_ps(mask, w);
        a0 = _mm512_fmadd_ps(_mm512_set1_ps(x0[c]), w0, a0);
        a1 = _mm512_fmadd_ps(_mm512_set1_ps(x1[c]), w0, a1);
        a2 = _mm512_fmadd_ps(_mm512_set1_ps(x2[c]), w0, a2);
        a3 = _mm512_fmadd_ps(_mm512_set1_ps(x3[c]), w0, a3);
      }
      _mm512_mask_storeu_ps(y0, mask, a0);
      _mm512_mask_storeu_ps(y1, mask, a1);
      _mm512_mask_storeu_ps(y2, mask, a2);
      _mm512_mask_storeu_ps(y3, mask, a3);
    }
    for (; p < n; ++p) {
      const float* x0 = X + rowOf(src, p) * ldx;
      float* y0 = Y + rowOf(dst, p) * ldy + j;
      __m512 a0 = _mm512_maskz_loadu_ps(mask, y0);
      const float* w = W + j;
      for (int c = 0; c < cin; ++c, w += cout)
        a0 = _mm512_fmadd_ps(_mm512_set1_ps(x0[c]), _mm512_maskz_loadu_ps(mask, w), a0);
      _mm512_mask_storeu_ps(y0, mask, a0);
    }
  }
}

__attribute__((target("avx512f"))) void wgaAvx512(int64_t n, const int32_t* src, const int32_t* dst, const float* X,
                                                  int64_t ldx, const float* G, int64_t ldg, int cin, int cout,
                                                  float* dW)
{
  constexpr int64_t kChunk = 128;
  for (int64_t p0 = 0; p0 < n; p0 += kChunk) {
    const int64_t p1 = p0 + kChunk < n ? p0 + kChunk : n;
    int c = 0;
    for (; c + 4 <= cin; c += 4) {
      for (int j = 0; j < cout; j += 16) {
        const __mmask16 mask =
            cout - j >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << (cout - j)) - 1u);
        float* w0 = dW + static_cast<int64_t>(c) * cout + j;
        __m512 a0 = _mm512_maskz_loadu_ps(mask, w0), a1 = _mm512_maskz_loadu_ps(mask, w0 + cout);
        __m512 a2 = _mm512_maskz_loadu_ps(mask, w0 + 2 * cout), a3 = _mm512_maskz_loadu_ps(mask, w0 + 3 * cout);
        for (int64_t p = p0; p < p1; ++p) {
          const float* x = X + rowOf(src, p) * ldx + c;
          const __m512 g0 = _mm512_maskz_loadu_ps(mask, G + rowOf(dst, p) * ldg + j);
          a0 = _mm512_fmadd_ps(_mm512_set1_ps(x[0]), g0, a0);
          a1 = _mm512_fmadd_ps(_mm512_set1_ps(x[1]), g0, a1);
          a2 = _mm512_fmadd_ps(_mm512_set1_ps(x[2]), g0, a2);
          a3 = _mm512_fmadd_ps(_mm512_set1_ps(x[3]), g0, a3);
        }
        _mm512_mask_storeu_ps(w0, mask, a0);
        _mm512_mask_storeu_ps(w0 + cout, mask, a1);
        _mm512_mask_storeu_ps(w0 + 2 * cout, mask, a2);
        _mm512_mask_storeu_ps(w0 + 3 * cout, mask, a3);
      }
    }
    for (; c < cin; ++c) {
      for (int j = 0; j < cout; j += 16) {
        const __mmask16 mask =
            cout - j >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1u << (cout - j)) - 1u);
        float* w0 = dW + static_cast<int64_t>(c) * cout + j;
        __m512 a0 = _mm512_maskz_loadu_ps(mask, w0);
        for (int64_t p = p0; p < p1; ++p)
          a0 = _mm512_fmadd_ps(_mm512_set1_ps(X[rowOf(src, p) * ldx + c]),
                               _mm512_maskz_loadu_ps(mask, G + rowOf(dst, p) * ldg + j), a0);
        _mm512_mask_storeu_ps(w0, mask, a0);
      }
    }
  }
}

#endif

using pcl_dgr::detail::cpuHasAvx2Fma;
using pcl_dgr::detail::cpuHasAvx512;

KernelIsa bestIsa(KernelIsa limit)
{
  if (limit == KernelIsa::Avx512 && cpuHasAvx512())
    return KernelIsa::Avx512;
  if (limit != KernelIsa::Generic && cpuHasAvx2Fma())
    return KernelIsa::Avx2Fma;
  return KernelIsa::Generic;
}

KernelIsa defaultIsa()
{
  // PCL_DGR_SPARSE_ISA=generic|avx2 caps the path (debugging, comparisons).
  const char* env = std::getenv("PCL_DGR_SPARSE_ISA");
  if (env && std::strcmp(env, "generic") == 0)
    return KernelIsa::Generic;
  if (env && std::strcmp(env, "avx2") == 0)
    return bestIsa(KernelIsa::Avx2Fma);
  return bestIsa(KernelIsa::Avx512);
}

std::atomic<int>& isaState()
{
  static std::atomic<int> state(static_cast<int>(defaultIsa()));
  return state;
}

} // namespace

KernelIsa kernelIsa() { return static_cast<KernelIsa>(isaState().load(std::memory_order_relaxed)); }

void setKernelIsa(KernelIsa isa) { isaState().store(static_cast<int>(bestIsa(isa)), std::memory_order_relaxed); }

bool kernelIsaSupported(KernelIsa isa) { return bestIsa(isa) == isa; }

const char* kernelIsaName()
{
  switch (kernelIsa()) {
  case KernelIsa::Avx512: return "avx512";
  case KernelIsa::Avx2Fma: return "avx2+fma";
  default: return "generic";
  }
}

void gatherGemmScatter(int64_t n, const int32_t* src, const int32_t* dst, const float* X, int64_t ldx, const float* W,
                       int cin, int cout, float* Y, int64_t ldy)
{
  if (n <= 0 || cin <= 0 || cout <= 0)
    return;
#ifdef PCL_DGR_SPARSE_HAVE_AVX2_PATH
  const KernelIsa isa = kernelIsa();
  if (isa == KernelIsa::Avx512)
    return ggsAvx512(n, src, dst, X, ldx, W, cin, cout, Y, ldy);
  if (isa == KernelIsa::Avx2Fma)
    return ggsAvx2(n, src, dst, X, ldx, W, cin, cout, Y, ldy);
#endif
  ggsGeneric(n, src, dst, X, ldx, W, cin, cout, Y, ldy);
}

void weightGradAccumulate(int64_t n, const int32_t* src, const int32_t* dst, const float* X, int64_t ldx,
                          const float* G, int64_t ldg, int cin, int cout, float* dW)
{
  if (n <= 0 || cin <= 0 || cout <= 0)
    return;
#ifdef PCL_DGR_SPARSE_HAVE_AVX2_PATH
  const KernelIsa isa = kernelIsa();
  if (isa == KernelIsa::Avx512)
    return wgaAvx512(n, src, dst, X, ldx, G, ldg, cin, cout, dW);
  if (isa == KernelIsa::Avx2Fma)
    return wgaAvx2(n, src, dst, X, ldx, G, ldg, cin, cout, dW);
#endif
  wgaGeneric(n, src, dst, X, ldx, G, ldg, cin, cout, dW);
}

} // namespace sparse
} // namespace pcl_dgr
