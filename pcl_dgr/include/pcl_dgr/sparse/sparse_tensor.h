#pragma once
/// @file
/// @brief Sparse tensor: features on a coordinate set of a coordinate manager, and the helpers that
/// build input tensors (one point per row) and de-duplicate coordinates.

#include <pcl_dgr/sparse/coordinate_manager.h>

#include <memory>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief Features (N x C float32) attached to the coordinate set of one tensor stride.
///
/// Cheap to copy: features are shared and immutable; operations return new tensors. All tensors of
/// one forward pass share one CoordinateManager.
class SparseTensor {
public:
  /// @brief An empty, invalid tensor.
  SparseTensor() = default;

  /// @brief Features on the existing set at @p tensor_stride of @p manager.
  /// @throws std::invalid_argument when the rows do not match the set's size.
  SparseTensor(std::shared_ptr<CoordinateManager> manager, int tensor_stride, FeatureMatrix features);

  /// @brief Input tensor at stride 1 from row-major N x @p dimension coordinates, with a new manager.
  ///
  /// Coordinates must be unique (row order is kept, so output row r belongs to input row r).
  /// @throws std::invalid_argument on duplicates (see deduplicateCoordinates()), size mismatch,
  /// bad dimension or coordinates beyond +-kMaxAbsCoordinate.
  static SparseTensor fromCoordinates(int dimension, const std::vector<int32_t>& coords, FeatureMatrix features);

  /// @brief Same from an N x D coordinate matrix.
  static SparseTensor fromCoordinates(const CoordinateMatrix& coords, FeatureMatrix features);

  /// @brief Input tensor with all-ones features of @p channels channels (DGR's 'ones' input).
  static SparseTensor withOnes(int dimension, const std::vector<int32_t>& coords, int channels = 1);

  /// @brief True for a default-constructed tensor.
  bool isNull() const { return !manager_; }
  /// @brief Coordinate dimension.
  int dimension() const { return manager_ ? manager_->dimension() : 0; }
  /// @brief Tensor stride of the coordinate set.
  int tensorStride() const { return stride_; }
  /// @brief Number of points (rows).
  int64_t size() const { return features_ ? features_->rows() : 0; }
  /// @brief Number of feature channels.
  int channels() const { return features_ ? static_cast<int>(features_->cols()) : 0; }
  /// @brief Feature matrix (rows aligned with coordinates()).
  const FeatureMatrix& features() const;
  /// @brief Coordinates of the rows.
  const CoordinateSet& coordinates() const { return manager_->coordinates(stride_); }
  /// @brief Shared coordinate manager.
  const std::shared_ptr<CoordinateManager>& manager() const { return manager_; }
  /// @brief A tensor on the same coordinates with other features (same row count required).
  SparseTensor withFeatures(FeatureMatrix features) const;

private:
  std::shared_ptr<CoordinateManager> manager_;
  int stride_ = 1;
  std::shared_ptr<const FeatureMatrix> features_;
};

/// @brief Result of deduplicateCoordinates().
struct Deduplication {
  std::vector<int32_t> coordinates;  ///< unique coordinates, row-major, first-occurrence order
  std::vector<int64_t> first_row;    ///< for each unique row: the input row it came from
  std::vector<int64_t> unique_index; ///< for each input row: its unique row (scatter outputs back)
};

/// @brief Removes duplicate coordinates keeping the first occurrence (stable order).
///
/// Typical use: build the tensor from @c coordinates (features gathered with @c first_row), run the
/// network, then give input row i the output row @c unique_index[i].
Deduplication deduplicateCoordinates(int dimension, const std::vector<int32_t>& coords);

/// @brief The networks' input: 'ones' features on the distinct rows of @p coords, and for each
/// input row the tensor row it became (@p row_of).
SparseTensor onesOnDistinctRows(int dimension, const std::vector<int32_t>& coords, std::vector<int64_t>& row_of);

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
