#pragma once
// Readers and writers of PLY and PCD files (internal to the io room). Every count, stride and offset
// in a header is checked against the bytes that are really there before anything is allocated, with
// overflow-safe arithmetic, so a hostile header ends in an IoError instead of a huge allocation.

#include <pcl_dgr/io/point_cloud_io.h>

#include <pcl/PCLPointCloud2.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl_dgr {
namespace io {
namespace detail {

/// What a file says about its sensor (PCD's VIEWPOINT); PLY has none.
struct SensorPose {
  Eigen::Vector4f origin = Eigen::Vector4f::Zero();
  Eigen::Quaternionf orientation = Eigen::Quaternionf::Identity();
};

/// Parses a whole PLY file held in memory into a blob whose fields are float32 (red/green/blue
/// become PCL's packed "rgb", nx/ny/nz become normal_x/y/z, as PCL's PLYReader names them).
void readPly(const std::string& path, const std::vector<char>& bytes, const ReadOptions& options,
             pcl::PCLPointCloud2& blob);
/// Parses a whole PCD file (ascii, binary or binary_compressed) held in memory the same way.
void readPcd(const std::string& path, const std::vector<char>& bytes, const ReadOptions& options,
             pcl::PCLPointCloud2& blob, SensorPose& sensor);

/// Writes a blob of float32 fields (and a packed rgb) as a binary little-endian PLY.
void writePly(const std::string& path, const pcl::PCLPointCloud2& blob);
/// Writes a blob as a binary PCD.
void writePcd(const std::string& path, const pcl::PCLPointCloud2& blob, const SensorPose& sensor);

/// a * b, or an IoError naming `what` when it overflows or exceeds `limit`.
std::uint64_t checkedProduct(std::uint64_t a, std::uint64_t b, std::uint64_t limit, const std::string& path,
                             const std::string& what);

} // namespace detail
} // namespace io
} // namespace pcl_dgr
