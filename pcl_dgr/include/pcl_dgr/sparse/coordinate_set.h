#pragma once
/// @file
/// @brief A set of integer coordinates at one tensor stride, with a hash from coordinate to row
/// (MinkowskiEngine's CoordinateMap).

#include <pcl_dgr/sparse/common.h>

#include <memory>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief Unique integer coordinates (D <= 6) at one tensor stride, in a stable row order.
///
/// Rows keep the order of first occurrence of the coordinates they were built from (ME keeps input
/// order for unique input coordinates; DGR relies on row r <-> correspondence r). Immutable once built.
class CoordinateSet {
public:
  /// @brief Builds a set from @p n coordinates (row-major n x @p dimension), keeping the first
  /// occurrence of each coordinate, in input order.
  /// @param inverse if not null, receives for every input row the row of the set holding it.
  /// @throws std::invalid_argument for a bad dimension, stride or a coordinate beyond
  /// +-kMaxAbsCoordinate.
  static std::shared_ptr<const CoordinateSet> build(int dimension, int tensor_stride, const int32_t* coords, int64_t n,
                                                    std::vector<int32_t>* inverse = nullptr);

  /// @brief Coordinate dimension D.
  int dimension() const { return dimension_; }
  /// @brief Tensor stride: every coordinate is a multiple of it (1 for input sets).
  int tensorStride() const { return stride_; }
  /// @brief Number of points (rows).
  int64_t size() const { return size_; }
  /// @brief The D coordinates of row @p i.
  const int32_t* row(int64_t i) const { return coords_.data() + i * dimension_; }
  /// @brief All coordinates, row-major size() x D.
  const std::vector<int32_t>& data() const { return coords_; }
  /// @brief Row of coordinate @p c (D values), or -1 when absent.
  int64_t find(const int32_t* c) const;

private:
  CoordinateSet(int dimension, int stride) : dimension_(dimension), stride_(stride) {}

  int dimension_;
  int stride_;
  int64_t size_ = 0;
  std::vector<int32_t> coords_;
  // Open addressing, linear probing; a slot packs (hash tag << 32 | row + 1), 0 = empty. The tag
  // avoids reading the coordinate row for most non-matching probes.
  std::vector<uint64_t> slots_;
  uint64_t mask_ = 0;
};

/// @brief Hash of D int32 coordinates (64-bit multiply-xor), shared by the coordinate hashes.
/// Inline: it sits on the hot path of every neighbour lookup.
inline uint64_t hashCoordinates(const int32_t* c, int dimension)
{
  // One independent multiply per axis (they run in parallel), then one finalising multiply: a short
  // dependency chain, and low bits (the table index) that depend on every coordinate bit.
  static constexpr uint64_t kMul[6] = {0x9E3779B97F4A7C15ull, 0xC2B2AE3D27D4EB4Full, 0x165667B19E3779F9ull,
                                       0xD6E8FEB86659FD93ull, 0xFF51AFD7ED558CCDull, 0xC4CEB9FE1A85EC53ull};
  uint64_t h = static_cast<uint64_t>(dimension);
  for (int d = 0; d < dimension; ++d)
    h ^= (static_cast<uint64_t>(static_cast<uint32_t>(c[d])) + 0x632BE59BD9B4E019ull) * kMul[d];
  h ^= h >> 32;
  h *= 0x94D049BB133111EBull;
  h ^= h >> 29;
  return h;
}

/// @brief True when the first @p n values of @p a and @p b are equal (short, inlinable).
inline bool equalCoordinates(const int32_t* a, const int32_t* b, int n)
{
  for (int d = 0; d < n; ++d)
    if (a[d] != b[d])
      return false;
  return true;
}

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
