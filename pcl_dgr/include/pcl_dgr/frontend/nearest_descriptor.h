#pragma once
/// @file Exact nearest descriptor search, the hot loop of feature matching, with a portable path
/// and an AVX2+FMA path chosen at run time. Raw pointers only: the AVX2 code is compiled with a
/// function-level target attribute, so no shared inline (Eigen) code is emitted with AVX.

#include <cstdint>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief For each row of A (na x dims, row-major) the index of the nearest row of B (nb x dims)
/// in Euclidean distance; ties go to the lowest index. Parallel over rows of A; the answer does
/// not depend on the thread count.
///
/// Blocks of 6 rows against blocks of 16 columns, as a brute-force search, but both sorted by
/// their projection on B's principal axis: a row block visits the column blocks outward from its
/// place on the axis and stops in each direction where the projections alone are farther apart
/// than every row's best distance. The answer is the brute-force one (every score is computed as
/// it would be there); on FPFH at 5 cm about 28 % of the blocks are visited.
/// @param allow_simd false forces the portable path (tests compare the two)
/// @param prune false visits every block (tests compare the answers)
void nearestDescriptorRows(const float* A, std::int64_t na, const float* B, std::int64_t nb, int dims, int* nearest,
                           bool allow_simd = true, bool prune = true);

/// @brief Name of the path in use ("avx2+fma" or "generic").
const char* nearestDescriptorIsa();

} // namespace frontend
} // namespace pcl_dgr

PCL_DGR_API_END
