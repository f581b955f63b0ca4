#pragma once
/// @file
/// @brief The coordinate manager shared by all tensors of one forward pass: coordinate sets per
/// tensor stride and the cache of kernel maps (MinkowskiEngine's CoordinateManager).

#include <pcl_dgr/sparse/kernel_map.h>

#include <map>
#include <memory>
#include <tuple>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief Coordinate sets by tensor stride and the kernel maps between them, built once and reused.
///
/// One manager serves one input (no batch dimension: one cloud pair per forward). All layers at a
/// stride share its coordinate set, so the decoder reuses the encoder's points (ME's transposed
/// convolution) and concatenation is row-aligned. Kernel maps are cached by (input stride, output
/// stride, kernel size); block convolutions at one level, and the strided convolution and its
/// transposed counterpart, share one map. Not thread-safe: use one manager per thread.
/// @brief A kernel map a layer will ask for: the arguments of CoordinateManager::kernelMap(), and
/// whether the layer reads it by input row (a transposed convolution).
struct KernelMapRequest {
  int in_stride = 1;
  int out_stride = 1;
  int kernel_size = 3;
  bool by_input = false;
};

class CoordinateManager {
public:
  /// @brief An empty manager for coordinates of dimension @p dimension (1..6).
  explicit CoordinateManager(int dimension);

  /// @brief Coordinate dimension D.
  int dimension() const { return dimension_; }

  /// @brief Registers the stride-1 input set. @throws std::logic_error if one exists.
  void setInput(std::shared_ptr<const CoordinateSet> set);

  /// @brief True if a set exists at @p tensor_stride.
  bool hasStride(int tensor_stride) const { return sets_.count(tensor_stride) != 0; }

  /// @brief The set at @p tensor_stride. @throws std::out_of_range if none.
  const CoordinateSet& coordinates(int tensor_stride) const;

  /// @brief The set at @p out_stride, created if absent by flooring the set at @p in_stride:
  /// { floor(c_d / s_out) * s_out }, first occurrences in row order (ME's stride_coordinate).
  const CoordinateSet& stridedCoordinates(int in_stride, int out_stride);

  /// @brief Kernel map from the set at @p in_stride to the set at @p out_stride (both must exist) for
  /// a hypercube of size @p kernel_size whose offsets are scaled by @p in_stride. Cached.
  const KernelMap& kernelMap(int in_stride, int out_stride, int kernel_size);

  /// @brief Builds, before the layers ask, the maps of @p requests that are not cached yet, and the
  /// coordinate sets they need (a coarser stride floored from the next finer one, as
  /// stridedCoordinates() would). The sets are built in order; the neighbour indexes, then the maps,
  /// are built concurrently, one per thread: most maps of a 5k-correspondence forward are too small
  /// to split across threads, and building them one after another left the second core idle.
  /// The maps are the ones kernelMap() would build.
  void prepareKernelMaps(const std::vector<KernelMapRequest>& requests);
  /// @brief Number of cached kernel maps.
  size_t cachedKernelMaps() const { return maps_.size(); }

  /// @brief Axes hashed by the neighbour index (default min(D, 3)); changing it drops cached indexes.
  void setSubspaceDims(int m);

  /// @brief Seconds spent building coordinate sets, neighbour indexes and kernel maps so far.
  double mapSeconds() const { return map_seconds_; }

private:
  const SubspaceIndex& subspaceIndex(int tensor_stride);

  int dimension_;
  int subspace_dims_;
  double map_seconds_ = 0.0;
  std::map<int, std::shared_ptr<const CoordinateSet>> sets_;
  std::map<int, std::unique_ptr<SubspaceIndex>> indexes_;
  std::map<std::tuple<int, int, int>, std::unique_ptr<KernelMap>> maps_;
};

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
