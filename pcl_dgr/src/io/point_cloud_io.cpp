#include <pcl_dgr/io/point_cloud_io.h>

#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <cstring>
#include <fstream>

namespace pcl_dgr {
namespace io {

namespace {

enum class Format { Ply, Pcd, Unknown };

Format detectFormat(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw IoError("cannot open '" + path + "'");
  char head[4] = {0, 0, 0, 0};
  in.read(head, 3);
  if (in.gcount() == 3 && std::strncmp(head, "ply", 3) == 0)
    return Format::Ply;
  // PCD files start with an optional comment block then "VERSION"/"FIELDS".
  in.clear();
  in.seekg(0);
  std::string line;
  for (int i = 0; i < 20 && std::getline(in, line); ++i) {
    if (line.rfind("VERSION", 0) == 0 || line.rfind("FIELDS", 0) == 0)
      return Format::Pcd;
    if (!line.empty() && line[0] != '#')
      break;
  }
  return Format::Unknown;
}

double readAsDouble(const std::uint8_t* p, std::uint8_t datatype)
{
  switch (datatype) {
  case pcl::PCLPointField::INT8: { std::int8_t v; std::memcpy(&v, p, 1); return v; }
  case pcl::PCLPointField::UINT8: { std::uint8_t v; std::memcpy(&v, p, 1); return v; }
  case pcl::PCLPointField::INT16: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
  case pcl::PCLPointField::UINT16: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
  case pcl::PCLPointField::INT32: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
  case pcl::PCLPointField::UINT32: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
  case pcl::PCLPointField::FLOAT32: { float v; std::memcpy(&v, p, 4); return v; }
  case pcl::PCLPointField::FLOAT64: { double v; std::memcpy(&v, p, 8); return v; }
  default: return 0.0;
  }
}

std::size_t sizeOf(std::uint8_t datatype)
{
  switch (datatype) {
  case pcl::PCLPointField::INT8:
  case pcl::PCLPointField::UINT8: return 1;
  case pcl::PCLPointField::INT16:
  case pcl::PCLPointField::UINT16: return 2;
  case pcl::PCLPointField::INT32:
  case pcl::PCLPointField::UINT32:
  case pcl::PCLPointField::FLOAT32: return 4;
  case pcl::PCLPointField::FLOAT64: return 8;
  default: return 0;
  }
}

// Packed colours are bit patterns, not numbers: converting them would destroy them.
bool isPackedColour(const std::string& name) { return name == "rgb" || name == "rgba"; }

// Rewrites the blob so every numeric field is float32 (packed colours and padding untouched).
void normaliseFieldTypes(pcl::PCLPointCloud2& blob, const std::string& path)
{
  bool needed = false;
  for (const auto& f : blob.fields)
    needed |= f.datatype != pcl::PCLPointField::FLOAT32 && !isPackedColour(f.name);
  if (!needed)
    return;

  pcl::PCLPointCloud2 out;
  out.header = blob.header;
  out.width = blob.width;
  out.height = blob.height;
  out.is_bigendian = false;
  out.is_dense = blob.is_dense;
  std::uint32_t offset = 0;
  for (const auto& f : blob.fields) {
    if (sizeOf(f.datatype) == 0)
      throw IoError("'" + path + "': field '" + f.name + "' has an unsupported data type");
    pcl::PCLPointField g = f;
    g.offset = offset;
    if (!isPackedColour(f.name))
      g.datatype = pcl::PCLPointField::FLOAT32;
    offset += static_cast<std::uint32_t>(sizeOf(g.datatype) * std::max<std::uint32_t>(1, g.count));
    out.fields.push_back(g);
  }
  out.point_step = offset;
  const std::size_t n = static_cast<std::size_t>(blob.width) * blob.height;
  out.row_step = out.point_step * out.width;
  out.data.resize(n * out.point_step);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* src = blob.data.data() + i * blob.point_step;
    std::uint8_t* dst = out.data.data() + i * out.point_step;
    for (std::size_t k = 0; k < blob.fields.size(); ++k) {
      const auto& f = blob.fields[k];
      const auto& g = out.fields[k];
      const std::uint32_t count = std::max<std::uint32_t>(1, f.count);
      for (std::uint32_t c = 0; c < count; ++c) {
        const std::uint8_t* s = src + f.offset + c * sizeOf(f.datatype);
        std::uint8_t* d = dst + g.offset + c * sizeOf(g.datatype);
        if (f.datatype == g.datatype) {
          std::memcpy(d, s, sizeOf(f.datatype));
        } else {
          const float v = static_cast<float>(readAsDouble(s, f.datatype));
          std::memcpy(d, &v, 4);
        }
      }
    }
  }
  blob = std::move(out);
}

bool hasField(const pcl::PCLPointCloud2& blob, const std::string& name)
{
  for (const auto& f : blob.fields)
    if (f.name == name)
      return true;
  return false;
}

} // namespace

void loadNormalisedBlob(const std::string& path, pcl::PCLPointCloud2& blob)
{
  const Format format = detectFormat(path);
  int rc = -1;
  if (format == Format::Ply)
    rc = pcl::io::loadPLYFile(path, blob);
  else if (format == Format::Pcd)
    rc = pcl::io::loadPCDFile(path, blob);
  else
    throw IoError("'" + path + "' is neither a PLY nor a PCD file");
  if (rc < 0)
    throw IoError("failed to read '" + path + "' (malformed or truncated " +
                  std::string(format == Format::Ply ? "PLY" : "PCD") + " file)");
  if (blob.is_bigendian)
    throw IoError("'" + path + "': big-endian data is not supported");
  if (!hasField(blob, "x") || !hasField(blob, "y") || !hasField(blob, "z"))
    throw IoError("'" + path + "' has no x, y, z fields");
  const std::size_t expected = static_cast<std::size_t>(blob.width) * blob.height * blob.point_step;
  if (blob.data.size() < expected)
    throw IoError("'" + path + "' is truncated: " + std::to_string(blob.data.size()) + " of " +
                  std::to_string(expected) + " bytes of point data");
  normaliseFieldTypes(blob, path);
}

// Adds zero-filled float fields for those of PointT the file lacks, so that fromPCLPointCloud2
// leaves them at 0 (as PCL would) without warning about every missing field.
template <typename PointT>
void addMissingFields(pcl::PCLPointCloud2& blob)
{
  std::vector<pcl::PCLPointField> missing;
  for (const auto& f : pcl::getFields<PointT>())
    if (f.name != "_" && !hasField(blob, f.name))
      missing.push_back(f);
  if (missing.empty())
    return;
  pcl::PCLPointCloud2 out = blob;
  out.fields.clear();
  out.fields = blob.fields;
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

template <typename PointT>
void loadPointCloud(const std::string& path, pcl::PointCloud<PointT>& cloud)
{
  pcl::PCLPointCloud2 blob;
  loadNormalisedBlob(path, blob);
  addMissingFields<PointT>(blob);
  pcl::fromPCLPointCloud2(blob, cloud);
  if (cloud.size() != static_cast<std::size_t>(blob.width) * blob.height)
    throw IoError("'" + path + "': point count mismatch after conversion");
}

template <typename PointT>
void savePointCloud(const std::string& path, const pcl::PointCloud<PointT>& cloud)
{
  const bool pcd = path.size() >= 4 && path.compare(path.size() - 4, 4, ".pcd") == 0;
  int rc = 0;
  if (cloud.empty()) // PCL refuses to write empty clouds; an empty result is still a valid file
  {
    std::ofstream out(path, std::ios::binary);
    if (!out)
      throw IoError("cannot write '" + path + "'");
    if (pcd)
      out << "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 0\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 0\nDATA binary\n";
    else
      out << "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    return;
  }
  // No camera element in the PLY: other readers (Open3D, CloudCompare) do not expect one.
  rc = pcd ? pcl::io::savePCDFileBinary(path, cloud) : pcl::PLYWriter().write(path, cloud, true, false);
  if (rc < 0)
    throw IoError("failed to write '" + path + "'");
}

#define PCL_DGR_INSTANTIATE_IO(T)                                                                       \
  template void loadPointCloud<T>(const std::string&, pcl::PointCloud<T>&);                            \
  template void savePointCloud<T>(const std::string&, const pcl::PointCloud<T>&);

PCL_DGR_INSTANTIATE_IO(pcl::PointXYZ)
PCL_DGR_INSTANTIATE_IO(pcl::PointXYZI)
PCL_DGR_INSTANTIATE_IO(pcl::PointXYZRGB)
PCL_DGR_INSTANTIATE_IO(pcl::PointNormal)
PCL_DGR_INSTANTIATE_IO(pcl::PointXYZRGBNormal)
#undef PCL_DGR_INSTANTIATE_IO

} // namespace io
} // namespace pcl_dgr
