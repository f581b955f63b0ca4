// PCD v0.7 (and the older headers without VERSION): ascii, binary and binary_compressed (LZF) data.
#include "cloud_file_format.h"
#include "fresh_memory.h"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>

namespace pcl_dgr {
namespace io {
namespace detail {

namespace {

std::vector<std::string> words(const std::string& line)
{
  std::istringstream ss(line);
  std::vector<std::string> out;
  std::string w;
  while (ss >> w)
    out.push_back(w);
  return out;
}

std::uint64_t parseCount(const std::string& s, const std::string& path, const std::string& what)
{
  std::uint64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size())
    throw IoError("'" + path + "': malformed " + what + " '" + s + "'");
  return v;
}

struct Field {
  std::string name;
  std::uint32_t size = 4;
  char type = 'F';
  std::uint32_t count = 1;
  std::uint64_t offset = 0; // in the file's point record
};

double decode(const char* p, const Field& f)
{
  switch (f.type) {
  case 'I':
    switch (f.size) {
    case 1: {
      std::int8_t v;
      std::memcpy(&v, p, 1);
      return v;
    }
    case 2: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case 4: {
      std::int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default: {
      std::int64_t v;
      std::memcpy(&v, p, 8);
      return static_cast<double>(v);
    }
    }
  case 'U':
    switch (f.size) {
    case 1: {
      std::uint8_t v;
      std::memcpy(&v, p, 1);
      return v;
    }
    case 2: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case 4: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default: {
      std::uint64_t v;
      std::memcpy(&v, p, 8);
      return static_cast<double>(v);
    }
    }
  default:
    if (f.size == 8) {
      double v;
      std::memcpy(&v, p, 8);
      return v;
    }
    float v;
    std::memcpy(&v, p, 4);
    return v;
  }
}

bool isPackedColour(const std::string& name) { return name == "rgb" || name == "rgba"; }

// LZF (the format of PCL's binary_compressed), decoded with every bound checked.
void lzfDecompress(const char* in, std::size_t in_size, char* out, std::size_t out_size, const std::string& path)
{
  std::size_t ip = 0, op = 0;
  while (ip < in_size) {
    const unsigned ctrl = static_cast<unsigned char>(in[ip++]);
    if (ctrl < 32) {
      const std::size_t run = ctrl + 1;
      if (ip + run > in_size || op + run > out_size)
        throw IoError("'" + path + "': corrupt compressed data");
      std::memcpy(out + op, in + ip, run);
      ip += run;
      op += run;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_size)
          throw IoError("'" + path + "': corrupt compressed data");
        len += static_cast<unsigned char>(in[ip++]);
      }
      len += 2;
      if (ip >= in_size)
        throw IoError("'" + path + "': corrupt compressed data");
      const std::size_t back = ((ctrl & 0x1F) << 8) + static_cast<unsigned char>(in[ip++]) + 1;
      if (back > op || op + len > out_size)
        throw IoError("'" + path + "': corrupt compressed data");
      for (std::size_t k = 0; k < len; ++k, ++op) // overlapping copies repeat bytes: byte by byte
        out[op] = out[op - back];
    }
  }
  if (op != out_size)
    throw IoError("'" + path + "': compressed data decode to " + std::to_string(op) + " bytes, expected " +
                  std::to_string(out_size));
}

} // namespace

void readPcd(const std::string& path, const std::vector<char>& bytes, const ReadOptions& options,
             pcl::PCLPointCloud2& blob, SensorPose& sensor)
{
  std::size_t pos = 0;
  std::vector<Field> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  bool have_width = false, have_points = false;
  std::string data;
  std::vector<std::string> sizes, types, counts;
  const std::size_t header_limit = std::min<std::size_t>(bytes.size(), 65536);
  while (pos < header_limit && data.empty()) {
    const void* nl = std::memchr(bytes.data() + pos, '\n', header_limit - pos);
    if (!nl)
      break;
    const std::size_t end = static_cast<std::size_t>(static_cast<const char*>(nl) - bytes.data());
    const std::string line(bytes.data() + pos, end - pos);
    pos = end + 1;
    const std::vector<std::string> w = words(line);
    if (w.empty() || w[0][0] == '#')
      continue;
    const std::string& key = w[0];
    if (key == "VERSION") {
    } else if (key == "FIELDS" || key == "COLUMNS") {
      fields.clear();
      for (std::size_t i = 1; i < w.size(); ++i) {
        Field f;
        f.name = w[i];
        fields.push_back(f);
      }
    } else if (key == "SIZE") {
      sizes.assign(w.begin() + 1, w.end());
    } else if (key == "TYPE") {
      types.assign(w.begin() + 1, w.end());
    } else if (key == "COUNT") {
      counts.assign(w.begin() + 1, w.end());
    } else if (key == "WIDTH" && w.size() == 2) {
      width = parseCount(w[1], path, "WIDTH");
      have_width = true;
    } else if (key == "HEIGHT" && w.size() == 2) {
      height = parseCount(w[1], path, "HEIGHT");
    } else if (key == "POINTS" && w.size() == 2) {
      points = parseCount(w[1], path, "POINTS");
      have_points = true;
    } else if (key == "VIEWPOINT" && w.size() == 8) {
      float v[7];
      for (int i = 0; i < 7; ++i) {
        const auto r = std::from_chars(w[i + 1].data(), w[i + 1].data() + w[i + 1].size(), v[i]);
        if (r.ec != std::errc())
          throw IoError("'" + path + "': malformed VIEWPOINT");
      }
      sensor.origin = Eigen::Vector4f(v[0], v[1], v[2], 0.0f);
      sensor.orientation = Eigen::Quaternionf(v[3], v[4], v[5], v[6]);
    } else if (key == "DATA" && w.size() == 2) {
      data = w[1];
    } else {
      throw IoError("'" + path + "': unexpected PCD header line '" + line + "'");
    }
  }
  if (data.empty())
    throw IoError("'" + path + "' is not a PCD file (no DATA line within its first 64 KiB)");
  if (fields.empty())
    throw IoError("'" + path + "': PCD header without FIELDS");
  if (sizes.size() != fields.size() || types.size() != fields.size() ||
      (!counts.empty() && counts.size() != fields.size()))
    throw IoError("'" + path + "': FIELDS, SIZE, TYPE and COUNT differ in length");
  std::uint64_t step = 0;
  for (std::size_t k = 0; k < fields.size(); ++k) {
    Field& f = fields[k];
    f.size = static_cast<std::uint32_t>(parseCount(sizes[k], path, "SIZE"));
    if (types[k].size() != 1 || std::string("IUF").find(types[k][0]) == std::string::npos)
      throw IoError("'" + path + "': unknown TYPE '" + types[k] + "'");
    f.type = types[k][0];
    if (!(f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8) || (f.type == 'F' && f.size != 4 && f.size != 8))
      throw IoError("'" + path + "': field '" + f.name + "' has an unsupported SIZE " + sizes[k]);
    const std::uint64_t count = counts.empty() ? 1 : parseCount(counts[k], path, "COUNT");
    if (count == 0 || count > 65536)
      throw IoError("'" + path + "': field '" + f.name + "' has COUNT " + std::to_string(count) +
                    " (1 to 65536 allowed)");
    f.count = static_cast<std::uint32_t>(count);
    f.offset = step;
    step += static_cast<std::uint64_t>(f.size) * count; // at most 65536 fields x 8 x 65536: no overflow
  }
  if (step == 0 || step > (1u << 24))
    throw IoError("'" + path + "': a point record of " + std::to_string(step) + " bytes is not plausible");
  if (!have_width && !have_points)
    throw IoError("'" + path + "': PCD header without WIDTH or POINTS");
  const std::uint64_t declared = checkedProduct(have_width ? width : points, have_width ? height : 1,
                                                std::numeric_limits<std::uint64_t>::max(), path, "WIDTH x HEIGHT");
  if (have_points && points != declared)
    throw IoError("'" + path + "': POINTS " + std::to_string(points) + " differs from WIDTH x HEIGHT " +
                  std::to_string(declared));
  if (declared > options.max_points || declared > std::numeric_limits<std::uint32_t>::max())
    throw IoError("'" + path + "' declares " + std::to_string(declared) + " points, more than the limit of " +
                  std::to_string(options.max_points) + " (ReadOptions::max_points)");
  auto has = [&](const char* n) {
    return std::any_of(fields.begin(), fields.end(), [&](const Field& f) { return f.name == n; });
  };
  if (!has("x") || !has("y") || !has("z"))
    throw IoError("'" + path + "' has no x, y, z fields");

  // Output layout: every value a float32, packed colours as their bit patterns, padding dropped.
  blob = pcl::PCLPointCloud2();
  std::uint32_t out_step = 0;
  std::vector<int> out_field(fields.size(), -1);
  for (std::size_t k = 0; k < fields.size(); ++k) {
    const Field& f = fields[k];
    if (f.name == "_")
      continue;
    pcl::PCLPointField g;
    g.name = f.name;
    g.offset = out_step;
    g.count = f.count;
    g.datatype = isPackedColour(f.name) && f.size == 4
                     ? (f.type == 'F' ? pcl::PCLPointField::FLOAT32 : pcl::PCLPointField::UINT32)
                     : pcl::PCLPointField::FLOAT32;
    out_field[k] = static_cast<int>(blob.fields.size());
    blob.fields.push_back(g);
    out_step += 4 * f.count;
  }
  const std::uint64_t n = declared;
  const std::uint64_t available = bytes.size() - pos;
  auto allocate = [&]() {
    blob.point_step = out_step;
    blob.width = static_cast<std::uint32_t>(have_width ? width : points);
    blob.height = static_cast<std::uint32_t>(have_width ? height : 1);
    blob.row_step = blob.point_step * blob.width;
    blob.is_bigendian = false;
    blob.is_dense = false;
    resizeFresh(blob.data, static_cast<std::size_t>(n) * out_step);
  };
  auto store = [&](std::size_t k, std::uint64_t i, std::uint32_t c, const char* src) {
    const Field& f = fields[k];
    std::uint8_t* dst =
        blob.data.data() + i * out_step + blob.fields[static_cast<std::size_t>(out_field[k])].offset + 4 * c;
    if (isPackedColour(f.name) && f.size == 4) {
      std::memcpy(dst, src, 4);
    } else {
      const float v = static_cast<float>(decode(src, f));
      std::memcpy(dst, &v, 4);
    }
  };

  if (data == "ascii") {
    std::uint64_t values_per_point = 0;
    for (const auto& f : fields)
      values_per_point += f.count;
    checkedProduct(n, 2 * values_per_point, available, path, "the ASCII point data");
    allocate();
    const char* p = bytes.data() + pos;
    const char* end = bytes.data() + bytes.size();
    for (std::uint64_t i = 0; i < n; ++i)
      for (std::size_t k = 0; k < fields.size(); ++k)
        for (std::uint32_t c = 0; c < fields[k].count; ++c) {
          while (p < end && (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n'))
            ++p;
          if (p == end)
            throw IoError("'" + path + "' is truncated (ASCII data ends early)");
          double v = 0.0;
          const char* start = p;
          if (*p == '+')
            ++p;
          auto r = std::from_chars(p, end, v);
          if (r.ec != std::errc()) {
            // PCL writes non-finite values as "nan"; from_chars accepts them, anything else is an error.
            throw IoError("'" + path + "': malformed number near byte " + std::to_string(start - bytes.data()));
          }
          p = r.ptr;
          if (out_field[k] < 0)
            continue;
          const Field& f = fields[k];
          char raw[8];
          if (isPackedColour(f.name) && f.size == 4) {
            // ASCII packed colours are the float (or integer) reinterpretation of the bits.
            if (f.type == 'F') {
              const float fv = static_cast<float>(v);
              std::memcpy(raw, &fv, 4);
            } else {
              const std::uint32_t uv = static_cast<std::uint32_t>(v);
              std::memcpy(raw, &uv, 4);
            }
            store(k, i, c, raw);
          } else {
            std::uint8_t* dst =
                blob.data.data() + i * out_step + blob.fields[static_cast<std::size_t>(out_field[k])].offset + 4 * c;
            const float fv = static_cast<float>(v);
            std::memcpy(dst, &fv, 4);
          }
        }
    return;
  }
  if (data == "binary") {
    checkedProduct(n, step, available, path, "the binary point data");
    allocate();
    const char* base = bytes.data() + pos;
    for (std::uint64_t i = 0; i < n; ++i)
      for (std::size_t k = 0; k < fields.size(); ++k)
        if (out_field[k] >= 0)
          for (std::uint32_t c = 0; c < fields[k].count; ++c)
            store(k, i, c, base + i * step + fields[k].offset + static_cast<std::uint64_t>(c) * fields[k].size);
    return;
  }
  if (data == "binary_compressed") {
    if (available < 8)
      throw IoError("'" + path + "' is truncated (no compressed block header)");
    std::uint32_t compressed = 0, uncompressed = 0;
    std::memcpy(&compressed, bytes.data() + pos, 4);
    std::memcpy(&uncompressed, bytes.data() + pos + 4, 4);
    const std::uint64_t expected =
        checkedProduct(n, step, std::numeric_limits<std::uint32_t>::max(), path, "the uncompressed point data");
    if (uncompressed != expected)
      throw IoError("'" + path + "': the compressed block holds " + std::to_string(uncompressed) + " bytes, " +
                    std::to_string(expected) + " expected");
    if (compressed > available - 8)
      throw IoError("'" + path + "' is truncated (compressed block of " + std::to_string(compressed) + " bytes)");
    // LZF expands at most 8193/32 per input byte: a bound on what `compressed` bytes can give.
    if (expected > static_cast<std::uint64_t>(compressed) * 260 + 64)
      throw IoError("'" + path + "': " + std::to_string(compressed) + " compressed bytes cannot hold " +
                    std::to_string(expected) + " bytes");
    std::vector<char> plain(static_cast<std::size_t>(expected));
    lzfDecompress(bytes.data() + pos + 8, compressed, plain.data(), plain.size(), path);
    allocate();
    // binary_compressed stores each field for all points, one field after the other.
    std::uint64_t field_start = 0;
    for (std::size_t k = 0; k < fields.size(); ++k) {
      const std::uint64_t field_bytes = static_cast<std::uint64_t>(fields[k].size) * fields[k].count;
      if (out_field[k] >= 0)
        for (std::uint64_t i = 0; i < n; ++i)
          for (std::uint32_t c = 0; c < fields[k].count; ++c)
            store(k, i, c,
                  plain.data() + field_start * n + i * field_bytes + static_cast<std::uint64_t>(c) * fields[k].size);
      field_start += field_bytes;
    }
    return;
  }
  throw IoError("'" + path + "': unknown DATA type '" + data + "'");
}

void writePcd(const std::string& path, const pcl::PCLPointCloud2& blob, const SensorPose& sensor)
{
  std::ofstream out(path, std::ios::binary);
  if (!out)
    throw IoError("cannot write '" + path + "'");
  std::vector<const pcl::PCLPointField*> kept;
  for (const auto& f : blob.fields)
    if (f.name != "_" && (f.datatype == pcl::PCLPointField::FLOAT32 || f.datatype == pcl::PCLPointField::UINT32))
      kept.push_back(&f);
  std::ostringstream fields, sizes, types, counts;
  std::uint32_t step = 0;
  for (const auto* f : kept) {
    const std::uint32_t count = std::max<std::uint32_t>(1, f->count);
    fields << ' ' << f->name;
    sizes << " 4";
    types << (f->datatype == pcl::PCLPointField::FLOAT32 ? " F" : " U");
    counts << ' ' << count;
    step += 4 * count;
  }
  const std::uint64_t n = static_cast<std::uint64_t>(blob.width) * blob.height;
  out << "# .PCD v0.7 - Point Cloud Data file format (written by pcl_dgr)\nVERSION 0.7\nFIELDS" << fields.str()
      << "\nSIZE" << sizes.str() << "\nTYPE" << types.str() << "\nCOUNT" << counts.str() << "\nWIDTH " << blob.width
      << "\nHEIGHT " << blob.height << "\nVIEWPOINT " << sensor.origin.x() << ' ' << sensor.origin.y() << ' '
      << sensor.origin.z() << ' ' << sensor.orientation.w() << ' ' << sensor.orientation.x() << ' '
      << sensor.orientation.y() << ' ' << sensor.orientation.z() << "\nPOINTS " << n << "\nDATA binary\n";
  std::vector<char> record(step);
  for (std::uint64_t i = 0; i < n; ++i) {
    std::size_t o = 0;
    for (const auto* f : kept) {
      const std::uint32_t bytes_of = 4 * std::max<std::uint32_t>(1, f->count);
      std::memcpy(record.data() + o, blob.data.data() + i * blob.point_step + f->offset, bytes_of);
      o += bytes_of;
    }
    out.write(record.data(), static_cast<std::streamsize>(record.size()));
  }
  if (!out)
    throw IoError("failed to write '" + path + "'");
}

} // namespace detail
} // namespace io
} // namespace pcl_dgr
