#pragma once
/// @file
/// @brief Basic types of the sparse engine (pcl_dgr::sparse): feature matrices, limits, threads.
///
/// The engine knows nothing of PCL: Eigen, OpenMP and the standard library only.

#include <Eigen/Core>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief Largest coordinate dimension the engine supports (6 = the DGR inlier network).
constexpr int kMaxDimension = 6;

/// @brief Largest absolute input coordinate; keeps floor-to-stride and offset arithmetic
/// (coordinate + offset * stride) far from int32 overflow.
constexpr int32_t kMaxAbsCoordinate = (1 << 29);

/// @brief N x C float32 features, row-major so that one point's channels are contiguous
/// (gather/scatter by row is the inner operation of every convolution).
using FeatureMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// @brief N x D int32 coordinates, row-major (one point per row).
using CoordinateMatrix = Eigen::Matrix<int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// @brief Number of threads the engine's OpenMP loops use (omp_get_max_threads(), 1 without OpenMP).
int maxThreads();

/// @brief Opt-in, process-wide: asks glibc's malloc to keep up to @p max_retained_bytes of freed
/// memory for reuse (mmap threshold 32 MiB, trim threshold @p max_retained_bytes) instead of
/// returning it to the system after every forward pass.
///
/// A forward pass allocates and frees a few MB to tens of MB of temporaries (kernel maps, features).
/// Where first-touch page faults are expensive (virtual machines, sandboxes: about 15 us per 4 KiB
/// page on the benchmark machine, against ~0.2 us on bare metal) this halves the forward time of the
/// compact network. The price is a resident set that does not shrink after the largest forward.
/// Call once at start-up, before other threads allocate. Returns false where unsupported (non-glibc).
bool retainFreedMemory(size_t max_retained_bytes = size_t(1) << 30);

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
