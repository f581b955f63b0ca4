#pragma once
/// @file Reading and writing point clouds: PLY and PCD readers of our own.
///
/// PCL 1.13's readers allocate from the header's point count before reading any data (a PLY that
/// declares 10^9 vertices takes 9 GB) and pcl::io::loadPLYFile into a PointXYZ cloud returns
/// success with every coordinate zero when the file stores `property double x` (as Open3D writes
/// it). These readers check every count, stride and offset of a header against the bytes the file
/// really holds before allocating, convert every numeric field to float32, and only then fill the
/// typed cloud; they need no pcl_io (and so no VTK) either.

#include <pcl/PCLPointCloud2.h>
#include <pcl/point_cloud.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace io {

/// @brief Thrown for unreadable, malformed or unsuitable files, with the path in the message.
class IoError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// @brief Limits of the readers.
struct ReadOptions {
  /// The most points a file may declare; a larger count is refused before anything is allocated.
  std::uint64_t max_points = 200000000;
};

/// @brief Reads a PLY (ASCII, binary little- or big-endian) or PCD (ascii, binary,
/// binary_compressed) file, the format detected from its first bytes, not its extension, into a
/// blob whose numeric fields are all float32 (PLY's red/green/blue become PCL's packed rgb).
/// @throws IoError if the file cannot be read, is malformed or truncated, declares more than
/// options.max_points points, or has no x, y, z fields.
void loadNormalisedBlob(const std::string& path, pcl::PCLPointCloud2& blob, const ReadOptions& options = {});

/// @brief Reads a PLY or PCD file into a typed cloud. Fields the point type has but the file lacks
/// stay default; x, y, z are required. A PCD's VIEWPOINT becomes the cloud's sensor_origin_ and
/// sensor_orientation_.
/// @throws IoError on failure (never returns a silently zeroed cloud).
template <typename PointT>
void loadPointCloud(const std::string& path, pcl::PointCloud<PointT>& cloud, const ReadOptions& options = {});

/// @brief Convenience overload returning a new cloud.
template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr loadPointCloud(const std::string& path, const ReadOptions& options = {})
{
  typename pcl::PointCloud<PointT>::Ptr cloud(new pcl::PointCloud<PointT>);
  loadPointCloud(path, *cloud, options);
  return cloud;
}

/// @brief Writes a binary little-endian PLY (or a binary PCD when the path ends in ".pcd") with the
/// point type's float fields and colour.
/// @throws IoError on failure.
template <typename PointT>
void savePointCloud(const std::string& path, const pcl::PointCloud<PointT>& cloud);

} // namespace io
} // namespace pcl_dgr

PCL_DGR_API_END
