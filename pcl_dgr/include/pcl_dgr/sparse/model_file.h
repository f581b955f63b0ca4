#pragma once
/// @file
/// @brief Versioned binary model file of a ResUNet: save, load (memory-mapped) and load from memory.
///
/// Format version 1 (all integers little-endian; spec in docs/sparse_engine.md):
///   header (64 bytes): magic "PDGRSPNN", u32 version, u32 header size, u64 file size, u64 metadata
///   offset, u64 metadata size, u64 tensor table offset, u32 tensor count, u32 reserved, u64 checksum of
///   header bytes [0, 56) + metadata + table;
///   metadata: u32 count, then (u32 length, key bytes, u32 length, value bytes) entries: "architecture"
///   (ResUNetConfig::toString()), "input_feature_type", "voxel_size", "train.<key>" ...;
///   table: per tensor u32 name length, name, u32 dtype (0 = float32), u32 ndim, i64 dims[ndim],
///   u64 data offset (multiple of 64), u64 byte size, u64 data checksum;
///   data: little-endian float32, each tensor 64-byte aligned so the file can be mapped in place.

#include <pcl_dgr/sparse/resunet.h>

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace sparse {

/// @brief Any problem with a model file: unreadable, truncated, corrupt, wrong version or architecture.
class ModelFileError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// @brief What a model file says about the network besides its weights.
struct ModelMetadata {
  ResUNetConfig architecture;                                ///< network architecture
  std::string input_feature_type = "ones";                   ///< e.g. "ones" (DGR's inlier_feature_type)
  double voxel_size = 0.05;                                  ///< voxel size in metres the model was trained at
  std::vector<std::pair<std::string, std::string>> training; ///< free-form training metadata, in order

  /// @brief Value of training key @p key, or @p fallback.
  std::string trainingValue(const std::string& key, const std::string& fallback = "") const;
};

/// @brief Options of ModelFile::load().
struct LoadOptions {
  bool verify_checksums = true;                       ///< verify the per-tensor checksums (reads all weights)
  bool use_mmap = true;                               ///< map the file (weights stay file-backed) or read it
  std::optional<ResUNetConfig> expected_architecture; ///< if set, a different architecture is an error
  int expected_dimension = 0;                         ///< if > 0, a different D is an error
  /// loadFromMemory only: the buffer stays valid and unchanged for as long as any network loaded
  /// from it (static data such as the model embedded in the library), so the weights are used in
  /// place instead of being copied (14 MB of fresh memory less for the default model).
  bool buffer_outlives_network = false;
};

/// @brief What a wrapper around the engine asks of a model (the 6D inlier network, FCGF), checked
/// once the metadata is read and before any weight is used.
struct ModelKind {
  std::string name;                        ///< e.g. "6D inlier network", for the error message
  int dimension = 0;                       ///< D of the coordinates
  int in_channels = 1;                     ///< input feature channels
  int out_channels = 0;                    ///< 0: any number of output channels
  bool normalized_output = false;          ///< the output must be L2-normalised
  std::string input_feature_type = "ones"; ///< the input features the wrapper builds

  /// @throws ModelFileError "not a NAME: ..." naming what differs.
  void check(const ModelMetadata& metadata) const;
  /// @brief Options that refuse a model of another dimension before its weights are read.
  LoadOptions loadOptions(bool buffer_outlives_network = false) const;
};

/// @brief A loaded model: metadata and network (whose weights may live in the mapped file).
class ModelFile {
public:
  /// @brief Format version written and read by this build.
  static constexpr uint32_t kFormatVersion = 1;

  /// @brief Writes @p net with @p metadata (its architecture field is replaced by net.config()).
  /// @throws ModelFileError when the file cannot be written.
  static void save(const std::string& path, const ResUNet& net, const ModelMetadata& metadata);
  /// @brief The bytes save() would write.
  static std::vector<uint8_t> serialize(const ResUNet& net, const ModelMetadata& metadata);

  /// @brief Loads a file; with use_mmap the weights are mapped privately (copy-on-write) rather than
  /// copied. @throws ModelFileError with a message naming the problem.
  static ModelFile load(const std::string& path, const LoadOptions& options = LoadOptions());
  /// @brief Loads from a buffer (e.g. a model embedded in the binary); the weights are copied.
  static ModelFile loadFromMemory(const void* data, size_t size, const LoadOptions& options = LoadOptions());
  /// @brief Reads only the header, metadata and table (cheap; checks the header checksum).
  static ModelMetadata readMetadata(const std::string& path);

  /// @brief Metadata.
  const ModelMetadata& metadata() const { return metadata_; }
  /// @brief The network (shared: the mapping lives as long as the network).
  const std::shared_ptr<ResUNet>& network() const { return network_; }
  /// @brief True when weights are memory-mapped.
  bool isMapped() const { return mapped_; }
  /// @brief Identifies the model's content: the header checksum covers the metadata and the tensor
  /// table, which holds every tensor's data checksum, so two files with different weights differ here.
  uint64_t checksum() const { return checksum_; }

private:
  ModelMetadata metadata_;
  std::shared_ptr<ResUNet> network_;
  bool mapped_ = false;
  uint64_t checksum_ = 0;
};

} // namespace sparse
} // namespace pcl_dgr

PCL_DGR_API_END
