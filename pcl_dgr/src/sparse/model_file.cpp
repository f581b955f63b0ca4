#include <pcl_dgr/sparse/checksum.h>
#include <pcl_dgr/sparse/model_file.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_dgr {
namespace sparse {

namespace {

constexpr char kMagic[8] = {'P', 'D', 'G', 'R', 'S', 'P', 'N', 'N'};
constexpr uint64_t kHeaderSize = 64;
constexpr uint64_t kAlign = 64;
constexpr uint32_t kDtypeFloat32 = 0;
constexpr uint32_t kMaxEntries = 1 << 16;
constexpr uint32_t kMaxStringLength = 1 << 20;
constexpr uint32_t kMaxTensorName = 1024;
constexpr uint32_t kMaxNdim = 8;

uint64_t alignUp(uint64_t x) { return (x + kAlign - 1) / kAlign * kAlign; }

// ---- writing -------------------------------------------------------------------------------------
void putU32(std::vector<uint8_t>& b, uint32_t v)
{
  const size_t o = b.size();
  b.resize(o + 4);
  std::memcpy(b.data() + o, &v, 4);
}
void putU64(std::vector<uint8_t>& b, uint64_t v)
{
  const size_t o = b.size();
  b.resize(o + 8);
  std::memcpy(b.data() + o, &v, 8);
}
void putString(std::vector<uint8_t>& b, const std::string& s)
{
  putU32(b, static_cast<uint32_t>(s.size()));
  b.insert(b.end(), s.begin(), s.end());
}

std::string formatDouble(double v)
{
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

// Writes the file through @p sink (called with consecutive byte ranges).
void writeModel(const ResUNet& net, const ModelMetadata& meta_in, const std::function<void(const void*, size_t)>& sink)
{
  const std::vector<const Parameter*> tensors = net.stateTensors();
  for (const Parameter* p : tensors)
    if (!p->isAllocated())
      throw ModelFileError("ModelFile::save: tensor '" + p->name() + "' is not allocated");
  std::vector<uint8_t> meta;
  std::vector<std::pair<std::string, std::string>> kv = {{"architecture", net.config().toString()},
                                                         {"input_feature_type", meta_in.input_feature_type},
                                                         {"voxel_size", formatDouble(meta_in.voxel_size)}};
  for (const auto& t : meta_in.training)
    kv.emplace_back("train." + t.first, t.second);
  putU32(meta, static_cast<uint32_t>(kv.size()));
  for (const auto& e : kv) {
    if (e.first.size() > kMaxStringLength || e.second.size() > kMaxStringLength)
      throw ModelFileError("ModelFile::save: metadata entry too long");
    putString(meta, e.first);
    putString(meta, e.second);
  }
  // Table size first (offsets depend on it).
  uint64_t table_size = 0;
  for (const Parameter* p : tensors)
    table_size += 4 + p->name().size() + 4 + 4 + 8 * p->shape().size() + 8 + 8 + 8;
  const uint64_t meta_offset = kHeaderSize;
  const uint64_t table_offset = meta_offset + meta.size();
  uint64_t data_offset = alignUp(table_offset + table_size);
  std::vector<uint8_t> table;
  std::vector<uint64_t> offsets;
  for (const Parameter* p : tensors) {
    const uint64_t bytes = static_cast<uint64_t>(p->numel()) * 4;
    putString(table, p->name());
    putU32(table, kDtypeFloat32);
    putU32(table, static_cast<uint32_t>(p->shape().size()));
    for (int64_t d : p->shape())
      putU64(table, static_cast<uint64_t>(d));
    putU64(table, data_offset);
    putU64(table, bytes);
    putU64(table, checksum64(p->data(), bytes));
    offsets.push_back(data_offset);
    data_offset = alignUp(data_offset + bytes);
  }
  const uint64_t file_size = data_offset;
  std::vector<uint8_t> header;
  header.insert(header.end(), kMagic, kMagic + 8);
  putU32(header, ModelFile::kFormatVersion);
  putU32(header, static_cast<uint32_t>(kHeaderSize));
  putU64(header, file_size);
  putU64(header, meta_offset);
  putU64(header, meta.size());
  putU64(header, table_offset);
  putU32(header, static_cast<uint32_t>(tensors.size()));
  putU32(header, 0);
  uint64_t h = checksum64(header.data(), header.size());
  h = checksum64(meta.data(), meta.size(), h);
  h = checksum64(table.data(), table.size(), h);
  putU64(header, h);
  sink(header.data(), header.size());
  sink(meta.data(), meta.size());
  sink(table.data(), table.size());
  static const uint8_t zeros[kAlign] = {0};
  uint64_t pos = table_offset + table.size();
  for (size_t i = 0; i < tensors.size(); ++i) {
    sink(zeros, offsets[i] - pos);
    const uint64_t bytes = static_cast<uint64_t>(tensors[i]->numel()) * 4;
    sink(tensors[i]->data(), bytes);
    pos = offsets[i] + bytes;
  }
  sink(zeros, file_size - pos);
}

// ---- reading -------------------------------------------------------------------------------------
struct Reader {
  const uint8_t* base;
  uint64_t size;
  uint64_t pos;
  uint64_t end;
  const char* what;

  void need(uint64_t n) const
  {
    if (n > end - pos)
      throw ModelFileError(std::string("model file: truncated or corrupt ") + what + " (needs " + std::to_string(n) +
                           " more bytes at offset " + std::to_string(pos) + ")");
  }
  template <typename T>
  T scalar()
  {
    need(sizeof(T));
    T v;
    std::memcpy(&v, base + pos, sizeof(T));
    pos += sizeof(T);
    return v;
  }
  uint32_t u32() { return scalar<uint32_t>(); }
  uint64_t u64() { return scalar<uint64_t>(); }
  std::string str(uint32_t max_len)
  {
    const uint32_t n = u32();
    if (n > max_len)
      throw ModelFileError(std::string("model file: string of ") + std::to_string(n) + " bytes in " + what +
                           " exceeds the limit");
    need(n);
    std::string s(reinterpret_cast<const char*>(base + pos), n);
    pos += n;
    return s;
  }
};

struct TensorEntry {
  std::string name;
  std::vector<int64_t> shape;
  uint64_t offset = 0, bytes = 0, checksum = 0;
};

struct Layout {
  ModelMetadata meta;
  std::vector<TensorEntry> tensors;
  uint64_t file_size = 0;
  uint64_t header_checksum = 0;
};

std::string shapeString(const std::vector<int64_t>& s)
{
  std::string r = "[";
  for (size_t i = 0; i < s.size(); ++i)
    r += (i ? ", " : "") + std::to_string(s[i]);
  return r + "]";
}

// Parses and validates header, metadata and table. @p size is the number of bytes available
// (the whole file, or only its head for readMetadata with @p head_only).
Layout parseLayout(const uint8_t* base, uint64_t size, uint64_t actual_file_size, bool head_only)
{
  if (size < kHeaderSize)
    throw ModelFileError("model file: truncated (" + std::to_string(size) + " bytes, the header alone needs 64)");
  if (std::memcmp(base, kMagic, 8) != 0)
    throw ModelFileError("model file: not a pcl_dgr sparse model (bad magic)");
  Reader r{base, size, 8, kHeaderSize, "header"};
  const uint32_t version = r.u32();
  if (version != ModelFile::kFormatVersion)
    throw ModelFileError("model file: unsupported format version " + std::to_string(version) +
                         " (this build reads version " + std::to_string(ModelFile::kFormatVersion) + ")");
  const uint32_t header_size = r.u32();
  const uint64_t file_size = r.u64();
  const uint64_t meta_offset = r.u64();
  const uint64_t meta_size = r.u64();
  const uint64_t table_offset = r.u64();
  const uint32_t count = r.u32();
  r.u32();
  const uint64_t header_checksum = r.u64();
  if (header_size != kHeaderSize || meta_offset != kHeaderSize)
    throw ModelFileError("model file: corrupt header (bad header size or metadata offset)");
  if (file_size != actual_file_size) {
    if (actual_file_size < file_size)
      throw ModelFileError("model file: truncated (" + std::to_string(actual_file_size) + " bytes, header says " +
                           std::to_string(file_size) + ")");
    throw ModelFileError("model file: size mismatch (" + std::to_string(actual_file_size) + " bytes, header says " +
                         std::to_string(file_size) + ")");
  }
  if (meta_size > file_size || table_offset != meta_offset + meta_size || table_offset > file_size)
    throw ModelFileError("model file: corrupt header (metadata/table outside the file)");
  if (count > kMaxEntries)
    throw ModelFileError("model file: corrupt header (tensor count " + std::to_string(count) + ")");

  // Table: parse to find its end, then verify the header checksum before trusting anything.
  Reader t{base, size, table_offset, std::min<uint64_t>(size, file_size), "tensor table"};
  if (table_offset > size)
    throw ModelFileError("model file: truncated (tensor table beyond the available bytes)");
  Layout out;
  out.file_size = file_size;
  out.header_checksum = header_checksum;
  out.tensors.resize(count);
  for (uint32_t i = 0; i < count; ++i) {
    TensorEntry& e = out.tensors[i];
    e.name = t.str(kMaxTensorName);
    const uint32_t dtype = t.u32();
    if (dtype != kDtypeFloat32)
      throw ModelFileError("model file: tensor '" + e.name + "' has unsupported dtype " + std::to_string(dtype));
    const uint32_t ndim = t.u32();
    if (ndim > kMaxNdim)
      throw ModelFileError("model file: tensor '" + e.name + "' has " + std::to_string(ndim) + " dimensions");
    uint64_t numel = 1;
    for (uint32_t d = 0; d < ndim; ++d) {
      const uint64_t v = t.u64();
      if (v > (uint64_t(1) << 40) || (v > 0 && numel > (uint64_t(1) << 40) / v))
        throw ModelFileError("model file: tensor '" + e.name + "' has an absurd shape");
      numel *= v;
      e.shape.push_back(static_cast<int64_t>(v));
    }
    e.offset = t.u64();
    e.bytes = t.u64();
    e.checksum = t.u64();
    if (e.bytes != numel * 4)
      throw ModelFileError("model file: tensor '" + e.name + "' byte size does not match its shape");
    if (e.offset % kAlign != 0 || e.offset > file_size || e.bytes > file_size - e.offset)
      throw ModelFileError("model file: tensor '" + e.name + "' data lies outside the file or is misaligned");
  }
  const uint64_t table_end = t.pos;
  uint64_t h = checksum64(base, 56);
  h = checksum64(base + meta_offset, meta_size, h);
  h = checksum64(base + table_offset, table_end - table_offset, h);
#ifndef FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION
  // (The fuzz target skips this test so that mutations reach the parsers behind it.)
  if (h != header_checksum)
    throw ModelFileError("model file: corrupt header, metadata or tensor table (checksum mismatch)");
#else
  (void)h;
  (void)header_checksum;
#endif
  for (const TensorEntry& e : out.tensors)
    if (e.offset < table_end)
      throw ModelFileError("model file: tensor '" + e.name + "' overlaps the tensor table");
  if (!head_only && file_size > size)
    throw ModelFileError("model file: truncated");

  Reader m{base, size, meta_offset, table_offset, "metadata"};
  const uint32_t n_meta = m.u32();
  if (n_meta > kMaxEntries)
    throw ModelFileError("model file: corrupt metadata (entry count)");
  std::map<std::string, std::string> kv;
  bool has_arch = false, has_type = false, has_voxel = false;
  for (uint32_t i = 0; i < n_meta; ++i) {
    std::string key = m.str(kMaxStringLength);
    std::string value = m.str(kMaxStringLength);
    if (key == "architecture") {
      try {
        out.meta.architecture = ResUNetConfig::fromString(value);
      } catch (const std::invalid_argument& ex) {
        throw ModelFileError(std::string("model file: bad architecture: ") + ex.what());
      }
      has_arch = true;
    } else if (key == "input_feature_type") {
      out.meta.input_feature_type = value;
      has_type = true;
    } else if (key == "voxel_size") {
      char* end = nullptr;
      out.meta.voxel_size = std::strtod(value.c_str(), &end);
      if (value.empty() || end != value.c_str() + value.size())
        throw ModelFileError("model file: bad voxel_size '" + value + "'");
      has_voxel = true;
    } else if (key.compare(0, 6, "train.") == 0) {
      out.meta.training.emplace_back(key.substr(6), value);
    } else {
      throw ModelFileError("model file: unknown metadata key '" + key + "'");
    }
  }
  if (m.pos != table_offset)
    throw ModelFileError("model file: corrupt metadata (size mismatch)");
  if (!has_arch || !has_type || !has_voxel)
    throw ModelFileError("model file: metadata lacks architecture, input_feature_type or voxel_size");
  return out;
}

struct Mapping {
  void* addr = nullptr;
  size_t length = 0;
  ~Mapping()
  {
    if (addr && addr != MAP_FAILED)
      munmap(addr, length);
  }
};

void checkExpectations(const ModelMetadata& meta, const LoadOptions& options)
{
  if (options.expected_dimension > 0 && meta.architecture.dimension != options.expected_dimension)
    throw ModelFileError("model file: wrong architecture: network dimension " +
                         std::to_string(meta.architecture.dimension) + ", expected " +
                         std::to_string(options.expected_dimension));
  if (options.expected_architecture && *options.expected_architecture != meta.architecture)
    throw ModelFileError("model file: wrong architecture: file has '" + meta.architecture.toString() + "', expected '" +
                         options.expected_architecture->toString() + "'");
}

// Builds the network from a validated layout over [base, base + size). With @p owner the tensors
// are bound in place (owner keeps the bytes alive), otherwise copied.
std::shared_ptr<ResUNet> buildNetwork(const Layout& layout, const uint8_t* base, uint64_t size,
                                      const std::shared_ptr<void>& owner, const LoadOptions& options)
{
  const ResUNetConfig& cfg = layout.meta.architecture;
  // Refuse before allocating: the architecture's tensors must fit in the file.
  if (static_cast<uint64_t>(cfg.storedFloatCount()) * 4 > size)
    throw ModelFileError("model file: wrong architecture: it needs " + std::to_string(cfg.storedFloatCount() * 4) +
                         " bytes of tensors, the file has " + std::to_string(size));
  auto net = std::make_shared<ResUNet>(cfg, false);
  std::vector<Parameter*> tensors = net->stateTensors();
  if (tensors.size() != layout.tensors.size())
    throw ModelFileError("model file: wrong architecture: " + std::to_string(layout.tensors.size()) +
                         " tensors, the architecture has " + std::to_string(tensors.size()));
  std::map<std::string, const TensorEntry*> by_name;
  for (const TensorEntry& e : layout.tensors)
    if (!by_name.emplace(e.name, &e).second)
      throw ModelFileError("model file: duplicate tensor '" + e.name + "'");
  std::vector<const TensorEntry*> entries;
  for (Parameter* p : tensors) {
    auto it = by_name.find(p->name());
    if (it == by_name.end())
      throw ModelFileError("model file: wrong architecture: missing tensor '" + p->name() + "'");
    if (it->second->shape != p->shape())
      throw ModelFileError("model file: wrong architecture: tensor '" + p->name() + "' has shape " +
                           shapeString(it->second->shape) + ", the architecture needs " + shapeString(p->shape()));
    entries.push_back(it->second);
  }
  if (options.verify_checksums) {
    const int64_t n = static_cast<int64_t>(entries.size());
    std::vector<char> bad(static_cast<size_t>(n), 0);
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1)
#endif
    for (int64_t i = 0; i < n; ++i) {
      const TensorEntry& e = *entries[static_cast<size_t>(i)];
      bad[static_cast<size_t>(i)] = checksum64(base + e.offset, e.bytes) != e.checksum;
    }
    for (int64_t i = 0; i < n; ++i)
      if (bad[static_cast<size_t>(i)])
        throw ModelFileError("model file: corrupt data in tensor '" + entries[static_cast<size_t>(i)]->name +
                             "' (checksum mismatch)");
  }
  for (size_t i = 0; i < tensors.size(); ++i) {
    const TensorEntry& e = *entries[i];
    if (owner) {
      // Offsets are multiples of 64 from a page-aligned (or malloc-aligned) base: float-aligned.
      tensors[i]->bindExternal(reinterpret_cast<const float*>(base + e.offset), owner);
    } else {
      tensors[i]->allocate();
      if (e.bytes)
        std::memcpy(tensors[i]->data(), base + e.offset, e.bytes);
    }
  }
  return net;
}

} // namespace

std::string ModelMetadata::trainingValue(const std::string& key, const std::string& fallback) const
{
  for (const auto& kv : training)
    if (kv.first == key)
      return kv.second;
  return fallback;
}

std::vector<uint8_t> ModelFile::serialize(const ResUNet& net, const ModelMetadata& metadata)
{
  std::vector<uint8_t> out;
  writeModel(net, metadata, [&](const void* p, size_t n) {
    const uint8_t* b = static_cast<const uint8_t*>(p);
    out.insert(out.end(), b, b + n);
  });
  return out;
}

void ModelFile::save(const std::string& path, const ResUNet& net, const ModelMetadata& metadata)
{
  // Write to a temporary name and rename, so a crash never leaves a truncated model behind.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f)
      throw ModelFileError("ModelFile::save: cannot open '" + tmp + "' for writing: " + std::strerror(errno));
    writeModel(net, metadata, [&](const void* p, size_t n) {
      if (n)
        f.write(static_cast<const char*>(p), static_cast<std::streamsize>(n));
    });
    f.flush();
    if (!f)
      throw ModelFileError("ModelFile::save: write to '" + tmp + "' failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw ModelFileError("ModelFile::save: cannot rename '" + tmp + "' to '" + path + "': " + std::strerror(errno));
  }
}

ModelFile ModelFile::loadFromMemory(const void* data, size_t size, const LoadOptions& options)
{
  if (!data && size)
    throw ModelFileError("model file: null buffer");
  const uint8_t* base = static_cast<const uint8_t*>(data);
  const Layout layout = parseLayout(base, size, size, false);
  checkExpectations(layout.meta, options);
  ModelFile mf;
  mf.metadata_ = layout.meta;
  mf.checksum_ = layout.header_checksum;
  std::shared_ptr<void> in_place;
  if (options.buffer_outlives_network && reinterpret_cast<std::uintptr_t>(base) % alignof(float) == 0)
    in_place = std::shared_ptr<void>(const_cast<uint8_t*>(base), [](void*) {});
  mf.network_ = buildNetwork(layout, base, size, in_place, options);
  return mf;
}

ModelFile ModelFile::load(const std::string& path, const LoadOptions& options)
{
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    throw ModelFileError("model file '" + path + "': cannot open: " + std::strerror(errno));
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw ModelFileError("model file '" + path + "': not a regular file");
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  std::shared_ptr<void> owner;
  const uint8_t* base = nullptr;
  bool mapped = false;
  try {
    if (size == 0)
      throw ModelFileError("model file: truncated (empty file)");
    if (options.use_mmap) {
      auto m = std::make_shared<Mapping>();
      m->length = static_cast<size_t>(size);
      // Read-only mapping: weights stay file-backed, shared with the page cache. (A writable private
      // mapping would make MAP_POPULATE break copy-on-write and copy the whole file into anonymous
      // memory.) Tensors that get written are copied by Parameter::data().
      const int flags = MAP_PRIVATE | (options.verify_checksums ? MAP_POPULATE : 0);
      m->addr = ::mmap(nullptr, m->length, PROT_READ, flags, fd, 0);
      if (m->addr == MAP_FAILED) {
        m->addr = nullptr;
        throw ModelFileError("model file '" + path + "': mmap failed: " + std::strerror(errno));
      }
      base = static_cast<const uint8_t*>(m->addr);
      owner = m;
      mapped = true;
    } else {
      auto buf = std::make_shared<std::vector<uint8_t>>(static_cast<size_t>(size));
      size_t got = 0;
      while (got < size) {
        const ssize_t r = ::read(fd, buf->data() + got, static_cast<size_t>(size - got));
        if (r <= 0)
          throw ModelFileError("model file '" + path + "': read failed");
        got += static_cast<size_t>(r);
      }
      base = buf->data();
      owner = buf;
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  try {
    const Layout layout = parseLayout(base, size, size, false);
    checkExpectations(layout.meta, options);
    ModelFile mf;
    mf.metadata_ = layout.meta;
    mf.checksum_ = layout.header_checksum;
    mf.network_ = buildNetwork(layout, base, size, owner, options);
    mf.mapped_ = mapped;
    return mf;
  } catch (const ModelFileError& e) {
    throw ModelFileError(std::string(e.what()) + " ['" + path + "']");
  }
}

ModelMetadata ModelFile::readMetadata(const std::string& path)
{
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f)
    throw ModelFileError("model file '" + path + "': cannot open: " + std::strerror(errno));
  const uint64_t file_size = static_cast<uint64_t>(f.tellg());
  f.seekg(0);
  std::vector<uint8_t> head(static_cast<size_t>(std::min<uint64_t>(file_size, kHeaderSize)));
  f.read(reinterpret_cast<char*>(head.data()), static_cast<std::streamsize>(head.size()));
  if (head.size() >= kHeaderSize) {
    uint64_t meta_size, count_pos = 48;
    std::memcpy(&meta_size, head.data() + 32, 8);
    uint32_t count;
    std::memcpy(&count, head.data() + count_pos, 4);
    // Metadata plus a generous bound on the table; the parser checks everything.
    const uint64_t want =
        std::min<uint64_t>(file_size, kHeaderSize + std::min<uint64_t>(meta_size, 1ull << 32) +
                                          static_cast<uint64_t>(std::min<uint32_t>(count, kMaxEntries)) *
                                              (4 + kMaxTensorName + 8 + 8 * kMaxNdim + 24));
    head.resize(static_cast<size_t>(want));
    f.seekg(0);
    f.read(reinterpret_cast<char*>(head.data()), static_cast<std::streamsize>(want));
  }
  try {
    return parseLayout(head.data(), head.size(), file_size, true).meta;
  } catch (const ModelFileError& e) {
    throw ModelFileError(std::string(e.what()) + " ['" + path + "']");
  }
}

void ModelKind::check(const ModelMetadata& metadata) const
{
  const ResUNetConfig& a = metadata.architecture;
  if (a.dimension != dimension || a.in_channels != in_channels || a.out_channels < 1 ||
      (out_channels > 0 && a.out_channels != out_channels) || (normalized_output && !a.normalize_output))
    throw ModelFileError("not a " + name + ": architecture has D=" + std::to_string(a.dimension) + ", " +
                         std::to_string(a.in_channels) + " input and " + std::to_string(a.out_channels) +
                         " output channels" + (a.normalize_output ? "" : ", unnormalised output") + " (expected " +
                         std::to_string(dimension) + ", " + std::to_string(in_channels) + ", " +
                         (out_channels > 0 ? std::to_string(out_channels) : std::string(">= 1")) +
                         (normalized_output ? ", normalised)" : ")"));
  if (metadata.input_feature_type != input_feature_type)
    throw ModelFileError("unsupported input feature type '" + metadata.input_feature_type + "' (expected '" +
                         input_feature_type + "')");
}

LoadOptions ModelKind::loadOptions(bool buffer_outlives_network) const
{
  LoadOptions o;
  o.expected_dimension = dimension;
  o.buffer_outlives_network = buffer_outlives_network;
  return o;
}

} // namespace sparse
} // namespace pcl_dgr
