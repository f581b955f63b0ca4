#pragma once
/// @file FCGF (Choy, Park, Koltun, ICCV 2019): 32-d learned descriptors per voxel from a 3D sparse
/// ResUNet on the voxel coordinates, the front end DGR uses in the paper.

#include <pcl_dgr/frontend/feature_matching.h>
#include <pcl_dgr/sparse/model_file.h>
#include <pcl_dgr/sparse/sparse_tensor.h>

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace frontend {

/// @brief The descriptor the front end computes when the caller gives none.
enum class Descriptor {
  Fpfh, ///< PCL's FPFH on the voxels (33 bins), with frame-free normals
  Fcgf  ///< FCGF from the 3D network (32-d)
};

/// @brief The 3D input of FCGF: integer voxel coordinates floor(p / v), one row per distinct voxel.
/// `row_of[i]` is the row of point i (points sharing a voxel share a descriptor).
struct VoxelTensor {
  sparse::SparseTensor tensor;
  std::vector<std::int64_t> row_of;
};

/// @brief Builds the 3D tensor ('ones' features). @throws std::invalid_argument for a non-finite
/// point, a non-positive voxel or coordinates beyond the engine's range.
VoxelTensor buildVoxelTensor(const std::vector<Eigen::Vector3f>& points, double voxel_size);

/// @brief A loaded FCGF network: D = 3, 'ones' input, L2-normalised output. Inference is const and
/// safe to call from several threads.
class FcgfNetwork {
public:
  using Ptr = std::shared_ptr<const FcgfNetwork>;

  /// @throws sparse::ModelFileError if the model is not a 3D descriptor network with 'ones' input.
  explicit FcgfNetwork(sparse::ModelFile model);
  /// @throws sparse::ModelFileError with a message naming the problem.
  static Ptr load(const std::string& path);
  /// @brief A model held in memory; with @p static_buffer its weights are used in place.
  static Ptr fromMemory(const void* data, std::size_t size, bool static_buffer = false);
  /// @brief The model shipped inside the library, or null when this build has none.
  static Ptr embedded();

  /// @brief Descriptor length (32 for the reference).
  int dimensions() const { return model_.metadata().architecture.out_channels; }
  /// @brief The voxel (m) the model was trained at; it sees voxel indices, so any voxel works
  /// where the clouds span as many voxels as its training clouds did.
  double trainedVoxelSize() const { return model_.metadata().voxel_size; }
  const sparse::ModelMetadata& metadata() const { return model_.metadata(); }
  /// @brief Identifies the weights (sparse::ModelFile::checksum()).
  std::uint64_t checksum() const { return model_.checksum(); }
  const sparse::ResUNet& network() const { return *model_.network(); }

  /// @brief One unit-length descriptor per point (row i for points[i]) at @p voxel_size.
  FeatureMatrix describe(const std::vector<Eigen::Vector3f>& points, double voxel_size) const;
  /// @brief One descriptor per row of @p voxels' tensor (per distinct voxel).
  FeatureMatrix describe(const VoxelTensor& voxels) const;

private:
  sparse::ModelFile model_;
};

} // namespace frontend
} // namespace pcl_dgr

PCL_DGR_API_END
