// Writes small valid PLY and PCD files, as the seed corpus of fuzz_cloud_file (the first byte of
// each seed picks the reader: 0 PLY, 1 PCD).
//   fuzz_cloud_file_seeds <dir>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

namespace {

void put(const std::string& dir, const std::string& name, char reader, const std::string& bytes)
{
  std::ofstream(dir + "/" + name, std::ios::binary) << reader << bytes;
}

std::string floats(const std::vector<float>& v)
{
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
}

} // namespace

int main(int argc, char** argv)
{
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <output directory>\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  put(dir, "ascii.ply", 0, "ply\nformat ascii 1.0\nelement vertex 2\n" + xyz + "end_header\n1 2 3\n-4.5 5e-3 nan\n");
  put(dir, "binary.ply", 0,
      "ply\nformat binary_little_endian 1.0\ncomment seed\nelement vertex 2\n" + xyz +
          "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n" + floats({1, 2, 3}) +
          "\x10\x20\x30" + floats({4, 5, 6}) + "\x40\x50\x60");
  put(dir, "faces.ply", 0,
      "ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list uchar int vertex_indices\nelement vertex 1\n"
      "property double x\nproperty double y\nproperty double z\nend_header\n" +
          std::string("\x01\x00\x00\x00\x00", 5) + std::string(24, '\x3f'));
  const std::string pcd_head =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
      "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n";
  put(dir, "ascii.pcd", 1, pcd_head + "DATA ascii\n1 2 3 4\n5 6 7 8\n");
  put(dir, "binary.pcd", 1, pcd_head + "DATA binary\n" + floats({1, 2, 3, 4, 5, 6, 7, 8}));
  // 32 bytes as one literal run: compressed 33 bytes, uncompressed 32.
  put(dir, "compressed.pcd", 1,
      pcd_head + "DATA binary_compressed\n" + std::string("\x21\x00\x00\x00\x20\x00\x00\x00\x1f", 9) +
          floats({1, 5, 2, 6, 3, 7, 4, 8}));
  put(dir, "rgb.pcd", 1,
      "VERSION 0.7\nFIELDS x y z rgb _\nSIZE 4 4 4 4 1\nTYPE F F F U U\nCOUNT 1 1 1 1 3\nWIDTH 1\nHEIGHT 1\nPOINTS 1\n"
      "DATA binary\n" +
          floats({1, 2, 3}) + std::string("\x11\x22\x33\x00\x00\x00\x00", 7));
  std::printf("wrote 7 seeds to %s\n", dir.c_str());
  return 0;
}
