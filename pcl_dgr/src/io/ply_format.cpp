// PLY (ascii, binary little- and big-endian): the vertex element, scalar properties.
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

std::uint64_t checkedProduct(std::uint64_t a, std::uint64_t b, std::uint64_t limit, const std::string& path,
                             const std::string& what)
{
  std::uint64_t r = 0;
  if (__builtin_mul_overflow(a, b, &r) || r > limit)
    throw IoError("'" + path + "': " + what + " (" + std::to_string(a) + " x " + std::to_string(b) +
                  ") exceeds what the file holds");
  return r;
}

namespace {

enum class Scalar { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

bool parseScalar(const std::string& name, Scalar& s)
{
  static const std::pair<const char*, Scalar> names[] = {
      {"char", Scalar::Int8},      {"int8", Scalar::Int8},       {"uchar", Scalar::UInt8},
      {"uint8", Scalar::UInt8},    {"short", Scalar::Int16},     {"int16", Scalar::Int16},
      {"ushort", Scalar::UInt16},  {"uint16", Scalar::UInt16},   {"int", Scalar::Int32},
      {"int32", Scalar::Int32},    {"uint", Scalar::UInt32},     {"uint32", Scalar::UInt32},
      {"float", Scalar::Float32},  {"float32", Scalar::Float32}, {"double", Scalar::Float64},
      {"float64", Scalar::Float64}};
  for (const auto& n : names)
    if (name == n.first) {
      s = n.second;
      return true;
    }
  return false;
}

std::size_t sizeOf(Scalar s)
{
  switch (s) {
  case Scalar::Int8:
  case Scalar::UInt8: return 1;
  case Scalar::Int16:
  case Scalar::UInt16: return 2;
  case Scalar::Int32:
  case Scalar::UInt32:
  case Scalar::Float32: return 4;
  case Scalar::Float64: return 8;
  }
  return 0;
}

double decode(const char* p, Scalar s, bool swap)
{
  unsigned char b[8];
  const std::size_t n = sizeOf(s);
  std::memcpy(b, p, n);
  if (swap)
    std::reverse(b, b + n);
  switch (s) {
  case Scalar::Int8: {
    std::int8_t v;
    std::memcpy(&v, b, 1);
    return v;
  }
  case Scalar::UInt8: {
    std::uint8_t v;
    std::memcpy(&v, b, 1);
    return v;
  }
  case Scalar::Int16: {
    std::int16_t v;
    std::memcpy(&v, b, 2);
    return v;
  }
  case Scalar::UInt16: {
    std::uint16_t v;
    std::memcpy(&v, b, 2);
    return v;
  }
  case Scalar::Int32: {
    std::int32_t v;
    std::memcpy(&v, b, 4);
    return v;
  }
  case Scalar::UInt32: {
    std::uint32_t v;
    std::memcpy(&v, b, 4);
    return v;
  }
  case Scalar::Float32: {
    float v;
    std::memcpy(&v, b, 4);
    return v;
  }
  case Scalar::Float64: {
    double v;
    std::memcpy(&v, b, 8);
    return v;
  }
  }
  return 0.0;
}

struct Property {
  std::string name;
  Scalar type = Scalar::Float32;
  bool list = false;
  Scalar count_type = Scalar::UInt8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  bool fixedSize() const
  {
    return std::none_of(properties.begin(), properties.end(), [](const Property& p) { return p.list; });
  }
  std::uint64_t stride() const
  {
    std::uint64_t s = 0;
    for (const auto& p : properties)
      s += sizeOf(p.type);
    return s;
  }
};

// Where each vertex property goes in the blob (-1: nowhere), and the colour channels.
struct Layout {
  std::vector<int> float_slot;                     // per vertex property: index of its float field, or -1
  int red = -1, green = -1, blue = -1, alpha = -1; // vertex property indices
  std::vector<std::string> float_names;
  bool colour() const { return red >= 0 && green >= 0 && blue >= 0; }
};

std::string pclName(const std::string& ply)
{
  if (ply == "nx")
    return "normal_x";
  if (ply == "ny")
    return "normal_y";
  if (ply == "nz")
    return "normal_z";
  return ply;
}

Layout layoutOf(const Element& vertex)
{
  Layout l;
  for (std::size_t k = 0; k < vertex.properties.size(); ++k) {
    const std::string& n = vertex.properties[k].name;
    int slot = -1;
    if (n == "red" || n == "r" || n == "diffuse_red")
      l.red = static_cast<int>(k);
    else if (n == "green" || n == "g" || n == "diffuse_green")
      l.green = static_cast<int>(k);
    else if (n == "blue" || n == "b" || n == "diffuse_blue")
      l.blue = static_cast<int>(k);
    else if (n == "alpha" || n == "a")
      l.alpha = static_cast<int>(k);
    else {
      slot = static_cast<int>(l.float_names.size());
      l.float_names.push_back(pclName(n));
    }
    l.float_slot.push_back(slot);
  }
  return l;
}

void makeBlob(const Layout& l, std::uint64_t n, pcl::PCLPointCloud2& blob)
{
  blob = pcl::PCLPointCloud2();
  std::uint32_t offset = 0;
  for (const auto& name : l.float_names) {
    pcl::PCLPointField f;
    f.name = name;
    f.offset = offset;
    f.datatype = pcl::PCLPointField::FLOAT32;
    f.count = 1;
    blob.fields.push_back(f);
    offset += 4;
  }
  if (l.colour()) {
    pcl::PCLPointField f;
    f.name = l.alpha >= 0 ? "rgba" : "rgb";
    f.offset = offset;
    f.datatype = l.alpha >= 0 ? pcl::PCLPointField::UINT32 : pcl::PCLPointField::FLOAT32;
    f.count = 1;
    blob.fields.push_back(f);
    offset += 4;
  }
  blob.point_step = offset;
  blob.width = static_cast<std::uint32_t>(n);
  blob.height = 1;
  blob.row_step = blob.point_step * blob.width;
  blob.is_bigendian = false;
  blob.is_dense = false;
  resizeFresh(blob.data, static_cast<std::size_t>(n) * blob.point_step);
}

void storeVertex(const Layout& l, const double* values, std::uint8_t* dst)
{
  for (std::size_t k = 0; k < l.float_slot.size(); ++k)
    if (l.float_slot[k] >= 0) {
      const float v = static_cast<float>(values[k]);
      std::memcpy(dst + 4 * l.float_slot[k], &v, 4);
    }
  if (l.colour()) {
    auto channel = [&](int k) {
      return static_cast<std::uint32_t>(std::clamp(values[static_cast<std::size_t>(k)], 0.0, 255.0));
    };
    const std::uint32_t a = l.alpha >= 0 ? channel(l.alpha) : 255u;
    const std::uint32_t rgb = (a << 24) | (channel(l.red) << 16) | (channel(l.green) << 8) | channel(l.blue);
    std::memcpy(dst + 4 * l.float_names.size(), &rgb, 4);
  }
}

} // namespace

void readPly(const std::string& path, const std::vector<char>& bytes, const ReadOptions& options,
             pcl::PCLPointCloud2& blob)
{
  // Header: text lines up to "end_header", at most 64 KiB.
  const std::size_t header_limit = std::min<std::size_t>(bytes.size(), 65536);
  std::size_t pos = 0;
  std::vector<std::string> lines;
  bool ended = false;
  while (pos < header_limit) {
    const void* nl = std::memchr(bytes.data() + pos, '\n', header_limit - pos);
    if (!nl)
      break;
    const std::size_t end = static_cast<std::size_t>(static_cast<const char*>(nl) - bytes.data());
    std::string line(bytes.data() + pos, end - pos);
    if (!line.empty() && line.back() == '\r')
      line.pop_back();
    pos = end + 1;
    if (line == "end_header") {
      ended = true;
      break;
    }
    lines.push_back(line);
  }
  if (!ended)
    throw IoError("'" + path + "' is not a PLY file (no end_header within its first 64 KiB)");
  if (lines.empty() || lines.front() != "ply")
    throw IoError("'" + path + "' is not a PLY file");

  enum class Encoding { Ascii, Little, Big } encoding = Encoding::Ascii;
  bool have_format = false;
  std::vector<Element> elements;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::istringstream ss(lines[i]);
    std::string word;
    ss >> word;
    if (word.empty() || word == "comment" || word == "obj_info")
      continue;
    if (word == "format") {
      std::string kind, version;
      ss >> kind >> version;
      if (kind == "ascii")
        encoding = Encoding::Ascii;
      else if (kind == "binary_little_endian")
        encoding = Encoding::Little;
      else if (kind == "binary_big_endian")
        encoding = Encoding::Big;
      else
        throw IoError("'" + path + "': unknown PLY format '" + kind + "'");
      have_format = true;
    } else if (word == "element") {
      Element e;
      std::string count;
      ss >> e.name >> count;
      const auto r = std::from_chars(count.data(), count.data() + count.size(), e.count);
      if (e.name.empty() || r.ec != std::errc() || r.ptr != count.data() + count.size())
        throw IoError("'" + path + "': malformed line '" + lines[i] + "'");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty())
        throw IoError("'" + path + "': property before any element");
      Property p;
      std::string type;
      ss >> type;
      if (type == "list") {
        std::string count_type, item_type;
        ss >> count_type >> item_type >> p.name;
        p.list = true;
        if (!parseScalar(count_type, p.count_type) || !parseScalar(item_type, p.type) || p.name.empty())
          throw IoError("'" + path + "': malformed line '" + lines[i] + "'");
        if (p.count_type == Scalar::Float32 || p.count_type == Scalar::Float64)
          throw IoError("'" + path + "': the length of list '" + p.name + "' must have an integer type");
      } else {
        ss >> p.name;
        if (!parseScalar(type, p.type) || p.name.empty())
          throw IoError("'" + path + "': malformed line '" + lines[i] + "'");
      }
      elements.back().properties.push_back(p);
    } else {
      throw IoError("'" + path + "': unexpected PLY header line '" + lines[i] + "'");
    }
  }
  if (!have_format)
    throw IoError("'" + path + "': PLY header without a format line");
  std::size_t vertex_index = elements.size();
  for (std::size_t e = 0; e < elements.size(); ++e)
    if (elements[e].name == "vertex") {
      vertex_index = e;
      break;
    }
  if (vertex_index == elements.size())
    throw IoError("'" + path + "' has no vertex element");
  const Element& vertex = elements[vertex_index];
  auto has = [&](const char* n) {
    return std::any_of(vertex.properties.begin(), vertex.properties.end(),
                       [&](const Property& p) { return p.name == n; });
  };
  if (!has("x") || !has("y") || !has("z"))
    throw IoError("'" + path + "' has no x, y, z fields");
  if (!vertex.fixedSize())
    throw IoError("'" + path + "': list properties in the vertex element are not supported");
  if (vertex.count > options.max_points)
    throw IoError("'" + path + "' declares " + std::to_string(vertex.count) + " vertices, more than the limit of " +
                  std::to_string(options.max_points) + " (ReadOptions::max_points)");

  const std::uint64_t available = bytes.size() - pos;
  const Layout layout = layoutOf(vertex);
  const std::size_t nprop = vertex.properties.size();
  std::vector<double> values(nprop);

  if (encoding == Encoding::Ascii) {
    // Every value takes at least two characters (a digit and a separator): a count the file
    // cannot hold is refused before the blob is allocated.
    std::uint64_t minimum = 0;
    for (std::size_t e = 0; e <= vertex_index; ++e)
      minimum += checkedProduct(elements[e].count, 2 * std::max<std::size_t>(1, elements[e].properties.size()),
                                available, path, "element '" + elements[e].name + "'");
    if (minimum > available)
      throw IoError("'" + path + "' is truncated: its header declares more data than the file holds");
    makeBlob(layout, vertex.count, blob);
    const char* p = bytes.data() + pos;
    const char* end = bytes.data() + bytes.size();
    auto next = [&](double& v) {
      while (p < end && (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n'))
        ++p;
      if (p == end)
        throw IoError("'" + path + "' is truncated (ASCII data ends early)");
      const char* start = p;
      if (*p == '+')
        ++p;
      const auto r = std::from_chars(p, end, v);
      if (r.ec != std::errc())
        throw IoError("'" + path + "': malformed number near byte " + std::to_string(start - bytes.data()));
      p = r.ptr;
    };
    for (std::size_t e = 0; e < vertex_index; ++e) // elements before the vertices: skip their values
      for (std::uint64_t i = 0; i < elements[e].count; ++i)
        for (const auto& prop : elements[e].properties) {
          double v = 0.0;
          next(v);
          if (prop.list) {
            if (!(v >= 0.0 && v < 1e7))
              throw IoError("'" + path + "': malformed list length");
            for (std::uint64_t k = 0, n = static_cast<std::uint64_t>(v); k < n; ++k)
              next(v);
          }
        }
    for (std::uint64_t i = 0; i < vertex.count; ++i) {
      for (std::size_t k = 0; k < nprop; ++k)
        next(values[k]);
      storeVertex(layout, values.data(), blob.data.data() + i * blob.point_step);
    }
    return;
  }

  const bool swap = encoding == Encoding::Big;
  std::uint64_t offset = pos;
  for (std::size_t e = 0; e < vertex_index; ++e) {
    const Element& el = elements[e];
    if (el.fixedSize()) {
      offset += checkedProduct(el.count, el.stride(), bytes.size() - offset, path, "element '" + el.name + "'");
      continue;
    }
    for (std::uint64_t i = 0; i < el.count; ++i)
      for (const auto& prop : el.properties) {
        if (!prop.list) {
          offset += sizeOf(prop.type);
        } else {
          if (offset + sizeOf(prop.count_type) > bytes.size())
            throw IoError("'" + path + "' is truncated");
          const double n = decode(bytes.data() + offset, prop.count_type, swap);
          offset += sizeOf(prop.count_type);
          // A list cannot hold more items than there are bytes left (and the cast must be defined).
          if (!(n >= 0.0 && n <= static_cast<double>(bytes.size())))
            throw IoError("'" + path + "': malformed list length");
          offset += checkedProduct(static_cast<std::uint64_t>(n), sizeOf(prop.type), bytes.size() - offset, path,
                                   "a list of element '" + el.name + "'");
        }
        if (offset > bytes.size())
          throw IoError("'" + path + "' is truncated");
      }
  }
  const std::uint64_t stride = vertex.stride();
  checkedProduct(vertex.count, stride, bytes.size() - offset, path, "the vertex data");
  makeBlob(layout, vertex.count, blob);
  std::vector<std::size_t> at(nprop);
  for (std::size_t k = 0, o = 0; k < nprop; o += sizeOf(vertex.properties[k].type), ++k)
    at[k] = o;
  const char* base = bytes.data() + offset;
  for (std::uint64_t i = 0; i < vertex.count; ++i) {
    const char* rec = base + i * stride;
    for (std::size_t k = 0; k < nprop; ++k)
      values[k] = decode(rec + at[k], vertex.properties[k].type, swap);
    storeVertex(layout, values.data(), blob.data.data() + i * blob.point_step);
  }
}

void writePly(const std::string& path, const pcl::PCLPointCloud2& blob)
{
  std::ofstream out(path, std::ios::binary);
  if (!out)
    throw IoError("cannot write '" + path + "'");
  const std::uint64_t n = static_cast<std::uint64_t>(blob.width) * blob.height;
  out << "ply\nformat binary_little_endian 1.0\ncomment written by pcl_dgr\nelement vertex " << n << "\n";
  struct Column {
    std::uint32_t offset;
    bool colour;
  };
  std::vector<Column> columns;
  for (const auto& f : blob.fields) {
    if (f.name == "_" || f.count != 1)
      continue;
    if (f.name == "rgb" || f.name == "rgba") {
      out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
      columns.push_back({f.offset, true});
    } else if (f.datatype == pcl::PCLPointField::FLOAT32) {
      std::string name = f.name;
      if (name == "normal_x")
        name = "nx";
      else if (name == "normal_y")
        name = "ny";
      else if (name == "normal_z")
        name = "nz";
      out << "property float " << name << "\n";
      columns.push_back({f.offset, false});
    }
  }
  out << "end_header\n";
  std::vector<char> record;
  for (std::uint64_t i = 0; i < n; ++i) {
    const std::uint8_t* src = blob.data.data() + i * blob.point_step;
    record.clear();
    for (const auto& c : columns) {
      if (c.colour) {
        std::uint32_t rgb;
        std::memcpy(&rgb, src + c.offset, 4);
        record.push_back(static_cast<char>((rgb >> 16) & 0xFF));
        record.push_back(static_cast<char>((rgb >> 8) & 0xFF));
        record.push_back(static_cast<char>(rgb & 0xFF));
      } else {
        record.insert(record.end(), reinterpret_cast<const char*>(src + c.offset),
                      reinterpret_cast<const char*>(src + c.offset) + 4);
      }
    }
    out.write(record.data(), static_cast<std::streamsize>(record.size()));
  }
  if (!out)
    throw IoError("failed to write '" + path + "'");
}

} // namespace detail
} // namespace io
} // namespace pcl_dgr
