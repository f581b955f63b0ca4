#pragma once
/// @file
/// @brief Hypercube kernel regions, kernel maps (input row -> output row per kernel offset) and the
/// sub-space neighbour index that builds them without probing k^D offsets per point.

#include <pcl_dgr/sparse/coordinate_set.h>

#include <memory>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief Number of offsets of a hypercube kernel of odd size @p kernel_size in @p dimension axes.
int64_t kernelVolume(int kernel_size, int dimension);

/// @brief Flat index of offset @p offset (D values in [-k/2, k/2]) in MinkowskiEngine's order:
/// sum_d (o_d + k/2) * k^d, axis 0 varying fastest.
int64_t kernelOffsetIndex(const int* offset, int dimension, int kernel_size);

/// @brief Inverse of kernelOffsetIndex: writes the D offsets of flat index @p index.
void kernelOffsetFromIndex(int64_t index, int dimension, int kernel_size, int* offset);

/// @brief Pairs grouped by kernel offset: for offset k the pairs are [begin[k], begin[k+1]),
/// sorted by @ref dst ascending (each dst appears at most once per offset, which makes the
/// per-offset scatter race-free when threads own disjoint dst ranges).
struct PairList {
  std::vector<int64_t> begin; ///< kernel volume + 1 entries
  std::vector<int32_t> src;   ///< row read (gathered)
  std::vector<int32_t> dst;   ///< row written (scattered)

  /// @brief Number of offsets.
  int64_t volume() const { return begin.empty() ? 0 : static_cast<int64_t>(begin.size()) - 1; }
  /// @brief Total number of pairs.
  int64_t size() const { return static_cast<int64_t>(src.size()); }
  /// @brief Pairs of offset @p k.
  int64_t count(int64_t k) const { return begin[k + 1] - begin[k]; }
};

/// @brief Index of a coordinate set on its first m axes (m = min(D, 3) by default): a hash from the
/// sub-space cell to the rows in it, each with its remaining D - m coordinates stored inline, sorted
/// on the first of them.
///
/// In 6D, inliers lie on a 3-D surface, so most of the 729 offsets of a 3^6 kernel are empty; probing
/// only the k^m sub-space cells and filtering the remaining axes costs k^m probes plus a scan of
/// the few rows found, instead of k^D hash probes per point.
class SubspaceIndex {
public:
  /// @brief Indexes @p set on its first @p subspace_dims axes (1..D).
  SubspaceIndex(const CoordinateSet& set, int subspace_dims);

  /// @brief Number of axes hashed (m).
  int subspaceDims() const { return m_; }
  /// @brief Number of non-empty cells.
  int64_t cellCount() const { return static_cast<int64_t>(cell_begin_.size()) - 1; }
  /// @brief The m coordinates of cell @p cell.
  const int32_t* cellKey(int64_t cell) const { return cell_keys_.data() + cell * m_; }
  /// @brief Entries of cell @p cell: [cellBegin(cell), cellBegin(cell + 1)).
  int64_t cellBegin(int64_t cell) const { return cell_begin_[static_cast<size_t>(cell)]; }
  /// @brief Rows of cell @p key (m values) as [begin, end) into entryRow()/entryRest(); false if empty.
  /// Inline: neighbour search spends most of its time here.
  bool lookup(const int32_t* key, int64_t& begin, int64_t& end) const
  {
    const uint64_t h = hashCoordinates(key, m_);
    const uint64_t tag = h >> 32;
    uint64_t pos = h & mask_;
    while (true) {
      const uint64_t slot = slots_[pos];
      if (slot == 0)
        return false;
      if ((slot >> 32) == tag) {
        const int64_t k = static_cast<int64_t>(slot & 0xFFFFFFFFull) - 1;
        if (equalCoordinates(cell_keys_.data() + k * m_, key, m_)) {
          begin = cell_begin_[static_cast<size_t>(k)];
          end = cell_begin_[static_cast<size_t>(k) + 1];
          return true;
        }
      }
      pos = (pos + 1) & mask_;
    }
  }
  /// @brief Row of entry @p e.
  int32_t entryRow(int64_t e) const { return rows_[e]; }
  /// @brief The D - m remaining coordinates of entry @p e.
  const int32_t* entryRest(int64_t e) const { return rest_.data() + e * (dimension_ - m_); }

private:
  int dimension_;
  int m_;
  std::vector<int32_t> cell_keys_;  // m per cell
  std::vector<int64_t> cell_begin_; // cells + 1
  std::vector<int32_t> rows_;
  std::vector<int32_t> rest_;
  std::vector<uint64_t> slots_; // (tag << 32 | cell + 1)
  uint64_t mask_ = 0;
};

/// @brief Kernel map between an input and an output coordinate set for one hypercube kernel:
/// for offset k, pair (i, u) means input row i sits at output coordinate u + o_k * region_stride.
class KernelMap {
public:
  /// @brief Takes ownership of pairs grouped by offset and sorted by output row.
  KernelMap(int64_t num_inputs, int64_t num_outputs, PairList by_output);

  /// @brief Builds the map of a convolution whose region uses @p region_stride (the input tensor
  /// stride, as in ME): output u gathers the input at u + o * region_stride for every offset o.
  ///
  /// Works on cells of the sub-space indexes rather than on points: when @p in and @p out are the same
  /// set (stride-1 convolution) each pair of neighbouring cells is visited once and both directions
  /// are emitted (offset k and its mirror K-1-k); otherwise every input cell visits only the output
  /// cells it can reach (1 or 2 per axis for k = 3, stride 2). Pairs are then sorted by (offset,
  /// output row), so the result does not depend on the number of threads.
  /// @param in_index, out_index the SubspaceIndex of @p in and @p out (same subspace dimension).
  static std::unique_ptr<KernelMap> build(const CoordinateSet& in, const SubspaceIndex& in_index,
                                          const CoordinateSet& out, const SubspaceIndex& out_index, int kernel_size,
                                          int region_stride);

  /// @brief Reference construction: for every output point, k^m sub-space probes, then filtering of
  /// the remaining axes. Same result as build(); kept for tests and comparisons.
  static std::unique_ptr<KernelMap> buildPerPoint(const CoordinateSet& in, const SubspaceIndex& in_index,
                                                  const CoordinateSet& out, int kernel_size, int region_stride);

  /// @brief Number of offsets (kernel volume).
  int64_t volume() const { return by_output_.volume(); }
  /// @brief Rows of the input set.
  int64_t numInputs() const { return num_inputs_; }
  /// @brief Rows of the output set.
  int64_t numOutputs() const { return num_outputs_; }
  /// @brief Total pairs over all offsets.
  int64_t numPairs() const { return by_output_.size(); }
  /// @brief Pairs with src = input row, dst = output row (forward of a convolution).
  const PairList& byOutput() const { return by_output_; }
  /// @brief Pairs with src = output row, dst = input row (transposed convolution, input gradients).
  /// Computed on first use (not thread-safe; a map belongs to one forward pass).
  const PairList& byInput() const;

private:
  int64_t num_inputs_;
  int64_t num_outputs_;
  PairList by_output_;
  mutable std::unique_ptr<PairList> by_input_;
};

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
