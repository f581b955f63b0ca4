#pragma once
/// @file Reading and writing point clouds without PCL 1.13's silent data loss.
///
/// pcl::io::loadPLYFile into a PointXYZ cloud returns success with every coordinate zero when the
/// file stores `property double x` (as Open3D writes it). These functions read the file into a
/// PCLPointCloud2 blob, convert every numeric field to float32, and only then fill the typed cloud,
/// so double, integer and float coordinates all arrive intact.

#include <pcl/PCLPointCloud2.h>
#include <pcl/point_cloud.h>

#include <stdexcept>
#include <string>

namespace pcl_dgr {
namespace io {

/// @brief Thrown for unreadable, malformed or unsuitable files, with the path in the message.
class IoError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

/// @brief Reads a PLY or PCD file (ASCII or binary; the format is detected from the file's first
/// bytes, not its extension) into a blob whose numeric fields are all float32.
/// @throws IoError if the file cannot be read, or has no x, y, z fields.
void loadNormalisedBlob(const std::string& path, pcl::PCLPointCloud2& blob);

/// @brief Reads a PLY or PCD file into a typed cloud. Fields the point type has but the file lacks
/// stay default; x, y, z are required.
/// @throws IoError on failure (never returns a silently zeroed cloud).
template <typename PointT>
void loadPointCloud(const std::string& path, pcl::PointCloud<PointT>& cloud);

/// @brief Convenience overload returning a new cloud.
template <typename PointT>
typename pcl::PointCloud<PointT>::Ptr loadPointCloud(const std::string& path)
{
  typename pcl::PointCloud<PointT>::Ptr cloud(new pcl::PointCloud<PointT>);
  loadPointCloud(path, *cloud);
  return cloud;
}

/// @brief Writes a binary little-endian PLY (or a binary PCD when the path ends in ".pcd").
/// @throws IoError on failure.
template <typename PointT>
void savePointCloud(const std::string& path, const pcl::PointCloud<PointT>& cloud);

} // namespace io
} // namespace pcl_dgr
