#pragma once
/// @file
/// @brief Raw-pointer kernels behind every convolution: fused gather-GEMM-scatter and the
/// weight-gradient accumulation, with a generic (SSE2) path and an AVX2+FMA path chosen at run time.
///
/// Kept free of Eigen types: the AVX2/AVX-512 functions are compiled with a function-level target
/// attribute, so no inline function of a shared header is ever emitted with AVX instructions
/// (the project builds without -march=native to match Debian's PCL).

#include <cstdint>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief Instruction-set path of the kernels.
enum class KernelIsa {
  Generic, ///< portable C++ (SSE2 on x86-64)
  Avx2Fma, ///< AVX2 + FMA
  Avx512   ///< AVX-512F (selected when the CPU supports it)
};

/// @brief The path currently used.
KernelIsa kernelIsa();
/// @brief Forces a path (tests compare them); a path the CPU lacks falls back to the best one it has.
void setKernelIsa(KernelIsa isa);
/// @brief True when the CPU can run @p isa.
bool kernelIsaSupported(KernelIsa isa);
/// @brief "generic", "avx2+fma" or "avx512".
const char* kernelIsaName();

/// @brief Y[dst[p], :] += X[src[p], :] * W for p in [0, n).
///
/// W is cin x cout row-major. A null @p src or @p dst means the identity (row p). Each output row
/// is accumulated in the same order (channel 0..cin-1) whatever n and the row position are, so
/// results do not depend on how the rows are split between threads.
void gatherGemmScatter(int64_t n, const int32_t* src, const int32_t* dst, const float* X, int64_t ldx, const float* W,
                       int cin, int cout, float* Y, int64_t ldy);

/// @brief dW += sum_p X[src[p], :]^T * G[dst[p], :] (dW is cin x cout row-major), p in order.
void weightGradAccumulate(int64_t n, const int32_t* src, const int32_t* dst, const float* X, int64_t ldx,
                          const float* G, int64_t ldg, int cin, int cout, float* dW);

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
