#pragma once
// A minimal PNG writer (8-bit RGB, uncompressed deflate blocks): enough for the tools' pictures
// without a dependency on libpng.
#include <array>
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcl_dgr_cli {

class RgbImage {
public:
  RgbImage(int width, int height, std::array<std::uint8_t, 3> background = {255, 255, 255})
      : width_(width), height_(height), pixels_(static_cast<std::size_t>(width) * height * 3)
  {
    for (std::size_t k = 0; k < pixels_.size(); k += 3)
      for (int c = 0; c < 3; ++c)
        pixels_[k + c] = background[c];
  }
  int width() const { return width_; }
  int height() const { return height_; }
  void set(int x, int y, std::array<std::uint8_t, 3> rgb)
  {
    if (x < 0 || y < 0 || x >= width_ || y >= height_)
      return;
    const std::size_t k = (static_cast<std::size_t>(y) * width_ + x) * 3;
    for (int c = 0; c < 3; ++c)
      pixels_[k + c] = rgb[c];
  }
  void disc(int cx, int cy, int radius, std::array<std::uint8_t, 3> rgb)
  {
    for (int y = -radius; y <= radius; ++y)
      for (int x = -radius; x <= radius; ++x)
        if (x * x + y * y <= radius * radius)
          set(cx + x, cy + y, rgb);
  }
  void line(int x0, int y0, int x1, int y1, std::array<std::uint8_t, 3> rgb)
  {
    const int steps = std::max(std::abs(x1 - x0), std::abs(y1 - y0));
    for (int s = 0; s <= steps; ++s) {
      const double f = steps ? static_cast<double>(s) / steps : 0.0;
      set(static_cast<int>(x0 + f * (x1 - x0) + 0.5), static_cast<int>(y0 + f * (y1 - y0) + 0.5), rgb);
    }
  }
  const std::vector<std::uint8_t>& pixels() const { return pixels_; }

private:
  int width_, height_;
  std::vector<std::uint8_t> pixels_;
};

namespace png_detail {

inline std::uint32_t crc32(const std::uint8_t* data, std::size_t n, std::uint32_t crc = 0xFFFFFFFFu)
{
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k)
      crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return crc;
}

inline void put32(std::vector<std::uint8_t>& out, std::uint32_t v)
{
  for (int s = 24; s >= 0; s -= 8)
    out.push_back(static_cast<std::uint8_t>(v >> s));
}

inline void chunk(std::ofstream& f, const char* type, const std::vector<std::uint8_t>& data)
{
  std::vector<std::uint8_t> buf;
  put32(buf, static_cast<std::uint32_t>(data.size()));
  buf.insert(buf.end(), type, type + 4);
  buf.insert(buf.end(), data.begin(), data.end());
  put32(buf, crc32(buf.data() + 4, buf.size() - 4) ^ 0xFFFFFFFFu);
  f.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
}

} // namespace png_detail

/// Writes the image as a PNG. @throws std::runtime_error when the file cannot be written.
inline void writePng(const std::string& path, const RgbImage& image)
{
  using namespace png_detail;
  std::vector<std::uint8_t> raw; // filter byte 0 + a row of RGB per scanline
  const std::size_t row = static_cast<std::size_t>(image.width()) * 3;
  for (int y = 0; y < image.height(); ++y) {
    raw.push_back(0);
    raw.insert(raw.end(), image.pixels().begin() + static_cast<long>(y * row),
               image.pixels().begin() + static_cast<long>((y + 1) * row));
  }
  std::vector<std::uint8_t> z = {0x78, 0x01}; // zlib header, stored blocks
  for (std::size_t off = 0; off < raw.size() || off == 0;) {
    const std::size_t n = std::min<std::size_t>(65535, raw.size() - off);
    const bool last = off + n >= raw.size();
    z.push_back(last ? 1 : 0);
    z.push_back(static_cast<std::uint8_t>(n & 0xFF));
    z.push_back(static_cast<std::uint8_t>(n >> 8));
    z.push_back(static_cast<std::uint8_t>(~n & 0xFF));
    z.push_back(static_cast<std::uint8_t>((~n >> 8) & 0xFF));
    z.insert(z.end(), raw.begin() + static_cast<long>(off), raw.begin() + static_cast<long>(off + n));
    off += n;
    if (last)
      break;
  }
  std::uint32_t a = 1, b = 0; // Adler-32 of the uncompressed data
  for (std::uint8_t v : raw) {
    a = (a + v) % 65521u;
    b = (b + a) % 65521u;
  }
  put32(z, (b << 16) | a);

  std::ofstream f(path, std::ios::binary);
  if (!f)
    throw std::runtime_error("cannot write '" + path + "'");
  const std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  f.write(reinterpret_cast<const char*>(signature), 8);
  std::vector<std::uint8_t> header;
  put32(header, static_cast<std::uint32_t>(image.width()));
  put32(header, static_cast<std::uint32_t>(image.height()));
  header.insert(header.end(), {8, 2, 0, 0, 0}); // 8-bit RGB, deflate, no interlace
  chunk(f, "IHDR", header);
  chunk(f, "IDAT", z);
  chunk(f, "IEND", {});
  if (!f)
    throw std::runtime_error("write failed: '" + path + "'");
}

} // namespace pcl_dgr_cli
