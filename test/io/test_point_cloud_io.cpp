// The I/O room: PLY/PCD in every numeric type, and the failure modes PCL 1.13 hides.
#include "test_support.h"

#include <pcl_dgr/io/pair_list.h>
#include <pcl_dgr/io/point_cloud_io.h>

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using pcl_dgr::io::IoError;

namespace {

const double kPoints[3][3] = {{1.5, 2.25, -3.125}, {0.1, 0.2, 0.3}, {10.0, -20.0, 30.0}};

fs::path tempFile(const std::string& name)
{
  const fs::path dir = fs::temp_directory_path() / ("pcl_dgr_io_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

// A PLY written the way Open3D writes one: 'property double x/y/z'.
std::string writeDoublePly(const std::string& name, bool binary)
{
  const fs::path path = tempFile(name);
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii")
      << " 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  for (const auto& p : kPoints) {
    if (binary)
      out.write(reinterpret_cast<const char*>(p), 3 * sizeof(double));
    else
      out << p[0] << ' ' << p[1] << ' ' << p[2] << '\n';
  }
  return path.string();
}

void checkPoints(const pcl::PointCloud<pcl::PointXYZ>& c)
{
  REQUIRE(c.size() == 3);
  for (int i = 0; i < 3; ++i) {
    CHECK(c[i].x == Approx(kPoints[i][0]));
    CHECK(c[i].y == Approx(kPoints[i][1]));
    CHECK(c[i].z == Approx(kPoints[i][2]));
  }
}

} // namespace

TEST_CASE("PCL 1.13 silently zeroes double PLY coordinates; our reader does not", "[io]")
{
  for (const bool binary : {true, false}) {
    const std::string path = writeDoublePly(binary ? "double_binary.ply" : "double_ascii.ply", binary);
    // The trap, reproduced so this test notices if PCL's behaviour changes.
    pcl::PointCloud<pcl::PointXYZ> raw;
    CHECK(pcl::io::loadPLYFile(path, raw) == 0);
    CHECK(raw.size() == 3);
    CHECK(raw[0].x == 0.0f);
    // Ours.
    pcl::PointCloud<pcl::PointXYZ> cloud;
    pcl_dgr::io::loadPointCloud(path, cloud);
    checkPoints(cloud);
  }
}

TEST_CASE("float PLY and PCD files round-trip, integer fields convert", "[io]")
{
  pcl::PointCloud<pcl::PointXYZ> c;
  for (const auto& p : kPoints)
    c.push_back(pcl::PointXYZ(static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])));
  for (const std::string ext : {".ply", ".pcd"}) {
    const std::string path = tempFile("roundtrip" + ext).string();
    pcl_dgr::io::savePointCloud(path, c);
    checkPoints(*pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(path));
  }
  // PCD with double and int16 fields.
  const std::string pcd = tempFile("mixed.pcd").string();
  {
    std::ofstream out(pcd);
    out << "VERSION .7\nFIELDS x y z intensity\nSIZE 8 8 8 2\nTYPE F F F I\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\n"
           "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n";
    for (int i = 0; i < 3; ++i)
      out << kPoints[i][0] << ' ' << kPoints[i][1] << ' ' << kPoints[i][2] << ' ' << 100 * i << '\n';
  }
  pcl::PointCloud<pcl::PointXYZI> ci;
  pcl_dgr::io::loadPointCloud(pcd, ci);
  REQUIRE(ci.size() == 3);
  CHECK(ci[2].x == Approx(10.0));
  CHECK(ci[2].intensity == Approx(200.0));
}

TEST_CASE("the real scans load with the right point counts", "[io][real]")
{
  CHECK(pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(
            pcl_dgr_test::dataFile("3dmatch/fragments/7-scenes-redkitchen/cloud_bin_0.ply"))
            ->size() == 258342);
  // The original scans carry a range_grid element after their vertices: PCL rebuilds an organised
  // 512 x 400 cloud with NaN where the scanner saw nothing; we read the 40256 measured points.
  const auto grid =
      pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pcl_dgr_test::dataFile("stanford_bunny/original/bun000.ply"));
  CHECK(grid->size() == 40256);
  CHECK(std::count_if(grid->begin(), grid->end(), [](const pcl::PointXYZ& p) { return std::isfinite(p.x); }) == 40256);
  CHECK(
      pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(pcl_dgr_test::dataFile("stanford_bunny/pcl_test/bun0.pcd"))->size() ==
      397);
  const auto hdl = pcl_dgr::io::loadPointCloud<pcl::PointXYZI>(pcl_dgr_test::dataFile("small_gicp_hdl32/source.ply"));
  CHECK(hdl->size() == 69792);
}

TEST_CASE("unreadable files fail with a clear error, never a silent empty cloud", "[io][bad-input]")
{
  pcl::PointCloud<pcl::PointXYZ> c;
  CHECK_THROWS_WITH(pcl_dgr::io::loadPointCloud(tempFile("missing.ply").string(), c), Catch::Contains("cannot open"));
  const std::string junk = tempFile("junk.ply").string();
  std::ofstream(junk) << "this is not a point cloud\n";
  CHECK_THROWS_WITH(pcl_dgr::io::loadPointCloud(junk, c), Catch::Contains("neither a PLY nor a PCD"));
  // A binary PLY cut short in its data section.
  const std::string full = writeDoublePly("full.ply", true);
  const std::string cut = tempFile("truncated.ply").string();
  {
    std::ifstream in(full, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() - 30);
  }
  CHECK_THROWS_AS(pcl_dgr::io::loadPointCloud(cut, c), IoError);
  // A PLY without coordinates.
  const std::string noxyz = tempFile("noxyz.ply").string();
  std::ofstream(noxyz) << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float intensity\nend_header\n1\n";
  CHECK_THROWS_WITH(pcl_dgr::io::loadPointCloud(noxyz, c), Catch::Contains("no x, y, z"));
}

TEST_CASE("pair lists, gt.log and matrices parse with the documented conventions", "[io]")
{
  const auto pairs = pcl_dgr::io::readPairList(pcl_dgr_test::dataFile("3dmatch/pairs.txt"));
  REQUIRE(pairs.size() == 9);
  CHECK(fs::exists(pairs[0].source_path)); // resolved against the list's folder
  CHECK(pairs[0].name == "cloud_bin_1->cloud_bin_0");
  CHECK(pairs[0].ground_truth(0, 0) == Approx(0.99692656));

  // gt.log entry (0, 1) of redkitchen is exactly pairs.txt's first line: src cloud_bin_1, tgt cloud_bin_0.
  const auto entries =
      pcl_dgr::io::readGtLog(pcl_dgr_test::dataFile("3dmatch/benchmarks/3DMatch/7-scenes-redkitchen/gt.log"));
  REQUIRE_FALSE(entries.empty());
  CHECK(entries[0].i == 0);
  CHECK(entries[0].j == 1);
  CHECK((entries[0].transform - pairs[0].ground_truth).cwiseAbs().maxCoeff() < 1e-7);
  const auto bench = pcl_dgr::io::read3DMatchBenchmark(
      pcl_dgr_test::dataFile("3dmatch/fragments/7-scenes-redkitchen"),
      pcl_dgr_test::dataFile("3dmatch/benchmarks/3DMatch/7-scenes-redkitchen/gt.log"), true);
  REQUIRE(bench.size() == 3); // (0,1), (0,4), (1,4) have full-resolution fragments here
  CHECK(bench[0].name == "cloud_bin_1->cloud_bin_0");

  // KITTI-style 3x4 lines and malformed lines.
  const std::string list = tempFile("pairs34.txt").string();
  std::ofstream(list) << "# comment\na.ply b.ply 1 0 0 0.5 0 1 0 0 0 0 1 0\n\n";
  const auto k = pcl_dgr::io::readPairList(list);
  REQUIRE(k.size() == 1);
  CHECK(k[0].ground_truth(0, 3) == 0.5);
  CHECK(k[0].ground_truth(3, 3) == 1.0);
  const std::string bad = tempFile("bad.txt").string();
  std::ofstream(bad) << "a.ply b.ply 1 2 3\n";
  CHECK_THROWS_WITH(pcl_dgr::io::readPairList(bad), Catch::Contains(":1:"));
  const std::string m = tempFile("m.txt").string();
  std::ofstream(m) << "1 0 0 1\n0 1 0 2\n0 0 1 3\n0 0 0 1\n";
  CHECK(pcl_dgr::io::readMatrix(m)(1, 3) == 2.0);
}

TEST_CASE("hostile headers end in a clear error before anything is allocated", "[io][bad-input]")
{
  pcl::PointCloud<pcl::PointXYZ> c;
  auto write = [](const std::string& name, const std::string& bytes) {
    const std::string path = tempFile(name).string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  };
  auto expectFast = [&](const std::string& path, const std::string& message) {
    const auto t0 = std::chrono::steady_clock::now();
    CHECK_THROWS_WITH(pcl_dgr::io::loadPointCloud(path, c), Catch::Contains(message));
    CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 1.0);
  };
  // A billion vertices declared, no data (PCL allocates 9 GB for this).
  expectFast(write("billion.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\n"
                                  "property float y\nproperty float z\nend_header\n"),
             "ReadOptions::max_points");
  expectFast(write("million.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1000000\nproperty float x\n"
                                  "property float y\nproperty float z\nend_header\n0123456789"),
             "exceeds what the file holds");
  expectFast(write("million_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 1000000\nproperty float x\n"
                                        "property float y\nproperty float z\nend_header\n1 2 3\n"),
             "exceeds what the file holds");
  // List lengths: a float length type (found by fuzz_cloud_file: a length of 2.4e28 was cast to an
  // integer), and a length larger than the file.
  expectFast(write("float_list.ply", "ply\nformat binary_big_endian 1.0\nelement face 2\n"
                                     "property list float int vertex_indices\nelement vertex 0\nproperty float x\n"
                                     "property float y\nproperty float z\nend_header\n" +
                                         std::string("\x6e\x9c\xa9\x00\x00\x00\x00\x00", 8)),
             "must have an integer type");
  expectFast(write("long_list.ply", "ply\nformat binary_little_endian 1.0\nelement face 1\n"
                                    "property list uint int vertex_indices\nelement vertex 0\nproperty float x\n"
                                    "property float y\nproperty float z\nend_header\n" +
                                        std::string("\xff\xff\xff\xff\x00\x00\x00\x00", 8)),
             "malformed list length");
  // Two billion points in a PCD, and a COUNT whose record size would overflow 32 bits.
  expectFast(write("billion.pcd", "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2000000000\n"
                                  "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2000000000\nDATA binary\n"),
             "ReadOptions::max_points");
  expectFast(write("count.pcd", "VERSION .7\nFIELDS x y z f\nSIZE 4 4 4 8\nTYPE F F F F\nCOUNT 1 1 1 4294967295\n"
                                "WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n"),
             "COUNT");
  expectFast(write("mismatch.pcd",
                   "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 10\nHEIGHT 10\n"
                   "POINTS 7\nDATA ascii\n"),
             "differs from WIDTH x HEIGHT");
  expectFast(write("short.pcd", "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000\nHEIGHT 1\n"
                                "POINTS 1000\nDATA binary\n0123"),
             "exceeds what the file holds");
  expectFast(write("lzf.pcd", std::string("VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000\n"
                                          "HEIGHT 1\nPOINTS 1000\nDATA binary_compressed\n") +
                                  std::string("\x64\x00\x00\x00\xe0\x2e\x00\x00", 8) + std::string(100, '\xff')),
             "corrupt compressed data");
  expectFast(write("fields.pcd", "VERSION .7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
                                 "POINTS 1\nDATA ascii\n1 2 3\n"),
             "differ in length");
  // The ceiling is the caller's to set.
  const std::string small =
      write("small.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                         "property float z\nend_header\n1 2 3\n4 5 6\n7 8 9\n");
  pcl_dgr::io::ReadOptions tight;
  tight.max_points = 2;
  CHECK_THROWS_WITH(pcl_dgr::io::loadPointCloud(small, c, tight), Catch::Contains("max_points"));
  pcl_dgr::io::loadPointCloud(small, c);
  CHECK(c.size() == 3);
}

TEST_CASE("PCD binary_compressed, big-endian PLY and elements before the vertices read as PCL writes them", "[io]")
{
  pcl::PointCloud<pcl::PointXYZI> cloud;
  for (int i = 0; i < 500; ++i) {
    pcl::PointXYZI p;
    p.x = 0.01f * i;
    p.y = std::sin(0.1f * i);
    p.z = -1.0f + 0.002f * i;
    p.intensity = static_cast<float>(i % 7);
    cloud.push_back(p);
  }
  cloud.sensor_origin_ = Eigen::Vector4f(1.0f, 2.0f, 3.0f, 0.0f);
  const std::string compressed = tempFile("compressed.pcd").string();
  REQUIRE(pcl::io::savePCDFileBinaryCompressed(compressed, cloud) == 0);
  pcl::PointCloud<pcl::PointXYZI> back;
  pcl_dgr::io::loadPointCloud(compressed, back);
  REQUIRE(back.size() == cloud.size());
  for (std::size_t i = 0; i < cloud.size(); i += 37) {
    CHECK(back[i].x == cloud[i].x);
    CHECK(back[i].z == cloud[i].z);
    CHECK(back[i].intensity == cloud[i].intensity);
  }
  CHECK(back.sensor_origin_.head<3>() == cloud.sensor_origin_.head<3>());
  // Our own writers round-trip through PCL's readers too.
  const std::string ours = tempFile("ours.pcd").string();
  pcl_dgr::io::savePointCloud(ours, cloud);
  pcl::PointCloud<pcl::PointXYZI> pcl_read;
  REQUIRE(pcl::io::loadPCDFile(ours, pcl_read) == 0);
  REQUIRE(pcl_read.size() == cloud.size());
  CHECK(pcl_read[123].intensity == cloud[123].intensity);

  // Big-endian binary PLY with a face element before the vertices.
  const std::string be = tempFile("big_endian.ply").string();
  {
    std::ofstream out(be, std::ios::binary);
    out << "ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
           "element vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
           "property uchar green\nproperty uchar blue\nend_header\n";
    auto putBig = [&](const void* v, std::size_t n) {
      const char* b = static_cast<const char*>(v);
      for (std::size_t k = n; k-- > 0;)
        out.put(b[k]);
    };
    out.put(static_cast<char>(3));
    for (int idx : {0, 1, 0})
      putBig(&idx, 4);
    const float xyz[2][3] = {{1.0f, 2.0f, 3.0f}, {-4.0f, 5.5f, 6.25f}};
    for (const auto& p : xyz) {
      for (float v : p)
        putBig(&v, 4);
      out.put(static_cast<char>(200));
      out.put(static_cast<char>(100));
      out.put(static_cast<char>(50));
    }
  }
  pcl::PointCloud<pcl::PointXYZRGB> rgb;
  pcl_dgr::io::loadPointCloud(be, rgb);
  REQUIRE(rgb.size() == 2);
  CHECK(rgb[1].x == -4.0f);
  CHECK(rgb[1].z == 6.25f);
  CHECK(static_cast<int>(rgb[1].r) == 200);
  CHECK(static_cast<int>(rgb[1].g) == 100);
  CHECK(static_cast<int>(rgb[1].b) == 50);
}
