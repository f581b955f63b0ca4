// libFuzzer target for the PLY and PCD readers (pcl_dgr::io).
//
// Every input must either read or raise IoError; anything else (crash, other exception, sanitizer
// report, an allocation beyond what the input can justify) is a finding. The first byte picks the
// reader, so that mutations of a PLY seed also exercise the PCD parser and vice versa; the reader's
// point ceiling is kept low so that a header alone cannot ask for gigabytes.
#include "../../pcl_dgr/src/io/cloud_file_format.h"

#include <pcl/conversions.h>
#include <pcl/point_types.h>

#include <cstdint>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  using namespace pcl_dgr::io;
  if (size < 1)
    return 0;
  const std::vector<char> bytes(reinterpret_cast<const char*>(data) + 1, reinterpret_cast<const char*>(data) + size);
  ReadOptions options;
  options.max_points = 1 << 20;
  pcl::PCLPointCloud2 blob;
  try {
    if (data[0] & 1) {
      detail::SensorPose sensor;
      detail::readPcd("fuzz.pcd", bytes, options, blob, sensor);
    } else {
      detail::readPly("fuzz.ply", bytes, options, blob);
    }
    // What was read must convert into a typed cloud of the size the blob says.
    if (blob.data.size() != static_cast<std::size_t>(blob.width) * blob.height * blob.point_step)
      __builtin_trap();
    if (blob.width > 0 && blob.height > 0) { // PCL's conversion is undefined on an empty blob
      pcl::PointCloud<pcl::PointXYZ> cloud;
      pcl::fromPCLPointCloud2(blob, cloud);
      if (cloud.size() != static_cast<std::size_t>(blob.width) * blob.height)
        __builtin_trap();
    }
  } catch (const IoError&) {
  }
  return 0;
}
