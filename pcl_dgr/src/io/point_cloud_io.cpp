#include <pcl_dgr/io/point_cloud_io.h>

#include "cloud_file_format.h"
#include "fresh_memory.h"

#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/point_types.h>

#include <cstring>
#include <fstream>

namespace pcl_dgr {
namespace io {

namespace {

enum class Format { Ply, Pcd, Unknown };

std::vector<char> readAll(const std::string& path)
{
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in)
    throw IoError("cannot open '" + path + "'");
  const std::streamoff size = in.tellg();
  if (size < 0)
    throw IoError("cannot read '" + path + "'");
  std::vector<char> bytes;
  detail::resizeFresh(bytes, static_cast<std::size_t>(size));
  in.seekg(0);
  if (size > 0 && !in.read(bytes.data(), size))
    throw IoError("cannot read '" + path + "'");
  return bytes;
}

Format detectFormat(const std::vector<char>& bytes)
{
  if (bytes.size() >= 3 && std::memcmp(bytes.data(), "ply", 3) == 0)
    return Format::Ply;
  // PCD files start with an optional comment block, then VERSION or FIELDS.
  std::size_t pos = 0;
  for (int line = 0; line < 20 && pos < bytes.size(); ++line) {
    const void* nl = std::memchr(bytes.data() + pos, '\n', bytes.size() - pos);
    const std::size_t end = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - bytes.data()) : bytes.size();
    const std::string text(bytes.data() + pos, std::min<std::size_t>(end - pos, 16));
    if (text.rfind("VERSION", 0) == 0 || text.rfind("FIELDS", 0) == 0)
      return Format::Pcd;
    if (!text.empty() && text[0] != '#')
      break;
    pos = end + 1;
  }
  return Format::Unknown;
}

void loadBlob(const std::string& path, pcl::PCLPointCloud2& blob, const ReadOptions& options,
              detail::SensorPose& sensor)
{
  const std::vector<char> bytes = readAll(path);
  switch (detectFormat(bytes)) {
  case Format::Ply: detail::readPly(path, bytes, options, blob); break;
  case Format::Pcd: detail::readPcd(path, bytes, options, blob, sensor); break;
  case Format::Unknown: throw IoError("'" + path + "' is neither a PLY nor a PCD file");
  }
}

bool hasField(const pcl::PCLPointCloud2& blob, const std::string& name)
{
  for (const auto& f : blob.fields)
    if (f.name == name)
      return true;
  return false;
}

std::size_t sizeOf(std::uint8_t datatype)
{
  switch (datatype) {
  case pcl::PCLPointField::INT8:
  case pcl::PCLPointField::UINT8: return 1;
  case pcl::PCLPointField::INT16:
  case pcl::PCLPointField::UINT16: return 2;
  case pcl::PCLPointField::FLOAT64: return 8;
  default: return 4;
  }
}

// Adds zero-filled fields for those of PointT the file lacks, so that fromPCLPointCloud2 leaves
// them at 0 (as PCL would) without warning about every missing field.
template <typename PointT>
void addMissingFields(pcl::PCLPointCloud2& blob)
{
  std::vector<pcl::PCLPointField> missing;
  for (const auto& f : pcl::getFields<PointT>())
    if (f.name != "_" && !hasField(blob, f.name) && !(f.name == "rgb" && hasField(blob, "rgba")) &&
        !(f.name == "rgba" && hasField(blob, "rgb")))
      missing.push_back(f);
  if (missing.empty())
    return;
  pcl::PCLPointCloud2 out = blob;
  std::uint32_t offset = blob.point_step;
  for (auto f : missing) {
    f.offset = offset;
    offset += static_cast<std::uint32_t>(sizeOf(f.datatype) * std::max<std::uint32_t>(1, f.count));
    out.fields.push_back(f);
  }
  out.point_step = offset;
  out.row_step = out.point_step * out.width;
  const std::size_t n = static_cast<std::size_t>(blob.width) * blob.height;
  out.data.assign(n * out.point_step, 0);
  for (std::size_t i = 0; i < n; ++i)
    std::memcpy(out.data.data() + i * out.point_step, blob.data.data() + i * blob.point_step, blob.point_step);
  blob = std::move(out);
}

} // namespace

void loadNormalisedBlob(const std::string& path, pcl::PCLPointCloud2& blob, const ReadOptions& options)
{
  detail::SensorPose sensor;
  loadBlob(path, blob, options, sensor);
}

template <typename PointT>
void loadPointCloud(const std::string& path, pcl::PointCloud<PointT>& cloud, const ReadOptions& options)
{
  pcl::PCLPointCloud2 blob;
  detail::SensorPose sensor;
  loadBlob(path, blob, options, sensor);
  addMissingFields<PointT>(blob);
  if (blob.width == 0 || blob.height == 0) {
    // PCL's conversion takes &cloud[0] of the empty cloud (undefined behaviour): nothing to convert.
    cloud.clear();
    cloud.width = 0;
    cloud.height = 1;
  } else {
    detail::resizeFresh(cloud.points, static_cast<std::size_t>(blob.width) * blob.height);
    pcl::fromPCLPointCloud2(blob, cloud);
  }
  if (cloud.size() != static_cast<std::size_t>(blob.width) * blob.height)
    throw IoError("'" + path + "': point count mismatch after conversion");
  cloud.sensor_origin_ = sensor.origin;
  cloud.sensor_orientation_ = sensor.orientation;
}

template <typename PointT>
void savePointCloud(const std::string& path, const pcl::PointCloud<PointT>& cloud)
{
  const bool pcd = path.size() >= 4 && path.compare(path.size() - 4, 4, ".pcd") == 0;
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2(cloud, blob);
  if (pcd) {
    detail::SensorPose sensor;
    sensor.origin = cloud.sensor_origin_;
    sensor.orientation = cloud.sensor_orientation_;
    detail::writePcd(path, blob, sensor);
  } else {
    detail::writePly(path, blob);
  }
}

#define PCL_DGR_INSTANTIATE_IO(T)                                                                                      \
  template PCL_DGR_INSTANTIATION void loadPointCloud<T>(const std::string&, pcl::PointCloud<T>&, const ReadOptions&);  \
  template PCL_DGR_INSTANTIATION void savePointCloud<T>(const std::string&, const pcl::PointCloud<T>&);

PCL_DGR_INSTANTIATE_IO(pcl::PointXYZ)
PCL_DGR_INSTANTIATE_IO(pcl::PointXYZI)
PCL_DGR_INSTANTIATE_IO(pcl::PointXYZRGB)
PCL_DGR_INSTANTIATE_IO(pcl::PointNormal)
PCL_DGR_INSTANTIATE_IO(pcl::PointXYZRGBNormal)
#undef PCL_DGR_INSTANTIATE_IO

} // namespace io
} // namespace pcl_dgr
