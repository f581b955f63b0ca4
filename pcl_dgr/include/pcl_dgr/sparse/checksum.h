#pragma once
/// @file
/// @brief The 64-bit checksum of model files.

#include <cstddef>
#include <cstdint>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief 64-bit multiply-xor-rotate checksum over 8-byte little-endian words, four independent lanes.
///
/// Chosen for speed (tens of GB/s, memory bound: a 0.9 GB model verifies in well under a second)
/// rather than cryptographic strength. Each step is a bijection of the lane state, so any change
/// confined to one 8-byte word is always detected; the length is mixed in, so truncation is too.
/// @param seed chains checksums of several ranges.
uint64_t checksum64(const void* data, size_t size, uint64_t seed = 0);

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
