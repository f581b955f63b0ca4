// Model file: round trips (mapped, read, from memory), metadata, and clear errors for truncated,
// corrupt, wrong-version and wrong-architecture files.
#include "sparse_test_utils.h"

#include <pcl_dgr/sparse/checksum.h>
#include <pcl_dgr/sparse/model_file.h>
#include <pcl_dgr/sparse/optimizer.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include <unistd.h>

using namespace pcl_dgr::sparse;
using namespace sparse_test;

namespace {
ResUNetConfig tinyConfig()
{
  ResUNetConfig c;
  c.name = "tiny";
  c.dimension = 6;
  c.in_channels = 1;
  c.out_channels = 1;
  c.conv1_kernel = 3;
  c.encoder_channels = {4, 6, 8};
  c.decoder_channels = {5, 4, 6};
  c.block_kernels = {3, 3, 1};
  c.down_kernels = {3, 3};
  return c;
}

ModelMetadata tinyMetadata()
{
  ModelMetadata m;
  m.input_feature_type = "ones";
  m.voxel_size = 0.05;
  m.training = {{"epochs", "3"}, {"dataset", "synthetic 3dmatch"}, {"note", "a=b;c"}};
  return m;
}

std::string tempPath(const std::string& name)
{
  return (std::filesystem::temp_directory_path() /
          ("pcl_dgr_test_" + std::to_string(getpid()) + "_" + name + ".pdgrnn"))
      .string();
}

std::vector<uint8_t> readBytes(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

uint64_t u64At(const std::vector<uint8_t>& b, size_t off)
{
  uint64_t v;
  std::memcpy(&v, b.data() + off, 8);
  return v;
}

// Recomputes the header checksum after a test edited header, metadata or table bytes.
void resealHeader(std::vector<uint8_t>& b)
{
  const uint64_t meta_size = u64At(b, 32), table_offset = u64At(b, 40);
  uint32_t count;
  std::memcpy(&count, b.data() + 48, 4);
  size_t pos = static_cast<size_t>(table_offset);
  for (uint32_t i = 0; i < count; ++i) {
    uint32_t len, ndim;
    std::memcpy(&len, b.data() + pos, 4);
    pos += 4 + len + 4;
    std::memcpy(&ndim, b.data() + pos, 4);
    pos += 4 + 8 * ndim + 24;
  }
  uint64_t h = checksum64(b.data(), 56);
  h = checksum64(b.data() + 64, meta_size, h);
  h = checksum64(b.data() + table_offset, pos - table_offset, h);
  std::memcpy(b.data() + 56, &h, 8);
}

// (offset, bytes) of the largest tensor, read from the table.
std::pair<size_t, size_t> largestTensor(const std::vector<uint8_t>& b)
{
  const uint64_t table_offset = u64At(b, 40);
  uint32_t count;
  std::memcpy(&count, b.data() + 48, 4);
  size_t pos = static_cast<size_t>(table_offset);
  std::pair<size_t, size_t> best{0, 0};
  for (uint32_t i = 0; i < count; ++i) {
    uint32_t len, ndim;
    std::memcpy(&len, b.data() + pos, 4);
    pos += 4 + len + 4;
    std::memcpy(&ndim, b.data() + pos, 4);
    pos += 4 + 8 * ndim;
    const size_t off = static_cast<size_t>(u64At(b, pos)), bytes = static_cast<size_t>(u64At(b, pos + 8));
    if (bytes > best.second)
      best = {off, bytes};
    pos += 24;
  }
  return best;
}

std::string errorOf(const std::vector<uint8_t>& b, const LoadOptions& o = LoadOptions())
{
  try {
    ModelFile::loadFromMemory(b.data(), b.size(), o);
  } catch (const ModelFileError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
} // namespace

TEST_CASE("model file round trip: mapped, read and from memory", "[sparse][model_file]")
{
  ResUNet net(tinyConfig());
  net.initialize(5);
  for (Parameter* p : net.stateTensors())
    if (p->name().find("running_mean") != std::string::npos)
      p->data()[0] = 0.25f;
  const std::string path = tempPath("roundtrip");
  ModelFile::save(path, net, tinyMetadata());
  const std::vector<int32_t> c = randomUniqueCoords(6, 200, 3, 1);
  const FeatureMatrix expect = net.infer(SparseTensor::withOnes(6, c)).features();

  for (int mode = 0; mode < 3; ++mode) {
    INFO("mode " << mode);
    LoadOptions o;
    o.use_mmap = mode == 0;
    const ModelFile mf = mode == 2 ? ModelFile::loadFromMemory(ModelFile::serialize(net, tinyMetadata()).data(),
                                                               ModelFile::serialize(net, tinyMetadata()).size())
                                   : ModelFile::load(path, o);
    CHECK(mf.isMapped() == (mode == 0));
    CHECK(mf.metadata().architecture == tinyConfig());
    CHECK(mf.metadata().input_feature_type == "ones");
    CHECK(mf.metadata().voxel_size == 0.05);
    CHECK(mf.metadata().training == tinyMetadata().training);
    CHECK(mf.metadata().trainingValue("epochs") == "3");
    const auto a = net.stateTensors();
    const auto b = mf.network()->stateTensors();
    REQUIRE(a.size() == b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      CHECK(a[i]->name() == b[i]->name());
      CHECK(std::memcmp(a[i]->data(), b[i]->data(), static_cast<size_t>(a[i]->numel()) * 4) == 0);
    }
    CHECK(mf.network()->infer(SparseTensor::withOnes(6, c)).features() == expect);
  }
  CHECK(ModelFile::readMetadata(path).architecture == tinyConfig());
  CHECK(ModelFile::serialize(net, tinyMetadata()) == readBytes(path));
  std::remove(path.c_str());
}

TEST_CASE("a mapped model trains copy-on-write and leaves the file untouched", "[sparse][model_file]")
{
  ResUNet net(tinyConfig());
  net.initialize(6);
  const std::string path = tempPath("cow");
  ModelFile::save(path, net, tinyMetadata());
  const std::vector<uint8_t> before = readBytes(path);
  {
    const ModelFile mf = ModelFile::load(path);
    ResUNet& m = *mf.network();
    SGD sgd(m.parameters(), 0.1, 0.9);
    m.forward(SparseTensor::withOnes(6, randomUniqueCoords(6, 100, 3, 2)), true);
    m.zeroGrad();
    m.backward(randomFeatures(100, 1, 3));
    sgd.step();
    CHECK(m.findTensor("final.bias")->data()[0] != net.findTensor("final.bias")->data()[0]);
  }
  CHECK(readBytes(path) == before);
  std::remove(path.c_str());
}

TEST_CASE("model file errors are clear and never crash", "[sparse][model_file]")
{
  ResUNet net(tinyConfig());
  net.initialize(7);
  const std::vector<uint8_t> good = ModelFile::serialize(net, tinyMetadata());
  REQUIRE(errorOf(good).empty());

  SECTION("truncated at any length")
  {
    std::vector<size_t> lengths = {0, 1, 8, 63, 64, 65, 100, good.size() - 1, good.size() - 64};
    for (size_t l = 0; l < good.size(); l += good.size() / 97 + 1)
      lengths.push_back(l);
    for (size_t l : lengths) {
      const std::vector<uint8_t> t(good.begin(), good.begin() + static_cast<long>(l));
      const std::string e = errorOf(t);
      INFO("length " << l << ": " << e);
      CHECK(contains(e, "truncated"));
    }
    const std::string path = tempPath("trunc");
    {
      std::ofstream f(path, std::ios::binary);
      f.write(reinterpret_cast<const char*>(good.data()), static_cast<std::streamsize>(good.size() / 2));
    }
    CHECK_THROWS_AS(ModelFile::load(path), ModelFileError);
    std::remove(path.c_str());
  }
  SECTION("bad magic, wrong version, trailing bytes")
  {
    std::vector<uint8_t> b = good;
    b[0] = 'X';
    CHECK(contains(errorOf(b), "bad magic"));
    b = good;
    const uint32_t v2 = 2;
    std::memcpy(b.data() + 8, &v2, 4);
    CHECK(contains(errorOf(b), "unsupported format version 2"));
    b = good;
    b.push_back(0);
    CHECK(contains(errorOf(b), "size mismatch"));
  }
  SECTION("corrupt header, metadata and tensor data")
  {
    std::vector<uint8_t> b = good;
    b[70] ^= 0x10; // metadata
    CHECK(contains(errorOf(b), "checksum mismatch"));
    b = good;
    const auto t = largestTensor(b);
    b[t.first + t.second / 2] ^= 0x01; // inside a tensor's data (padding is not covered)
    const std::string e = errorOf(b);
    CHECK(contains(e, "corrupt data in tensor"));
    LoadOptions nocheck;
    nocheck.verify_checksums = false;
    CHECK(errorOf(b, nocheck).empty());
  }
  SECTION("wrong architecture")
  {
    LoadOptions o;
    o.expected_architecture = ResUNetConfig::compact();
    CHECK(contains(errorOf(good, o), "wrong architecture"));
    o = LoadOptions();
    o.expected_dimension = 3;
    CHECK(contains(errorOf(good, o), "wrong architecture"));
    // Architecture text edited (same length) so that it no longer matches the tensors.
    std::vector<uint8_t> b = good;
    const std::string from = "enc=4,6,8", to = "enc=4,7,8";
    auto it = std::search(b.begin(), b.end(), from.begin(), from.end());
    REQUIRE(it != b.end());
    std::copy(to.begin(), to.end(), it);
    resealHeader(b);
    const std::string e = errorOf(b);
    INFO(e);
    CHECK(contains(e, "wrong architecture"));
    // Unparseable architecture.
    b = good;
    it = std::search(b.begin(), b.end(), from.begin(), from.end());
    const std::string junk = "enc=4,x,8";
    std::copy(junk.begin(), junk.end(), it);
    resealHeader(b);
    CHECK(contains(errorOf(b), "bad architecture"));
  }
  SECTION("missing and unreadable files")
  {
    try {
      ModelFile::load("/nonexistent/model.pdgrnn");
      FAIL("no exception");
    } catch (const ModelFileError& e) {
      CHECK(contains(e.what(), "cannot open"));
    }
    CHECK_THROWS_AS(ModelFile::load(std::filesystem::temp_directory_path().string()), ModelFileError);
    CHECK_THROWS_AS(ModelFile::loadFromMemory(nullptr, 0), ModelFileError);
  }
}

TEST_CASE("checksum detects single-word changes and truncation", "[sparse][model_file]")
{
  std::vector<uint8_t> b(1000);
  for (size_t i = 0; i < b.size(); ++i)
    b[i] = static_cast<uint8_t>(i * 37);
  const uint64_t h = checksum64(b.data(), b.size());
  for (size_t i = 0; i < b.size(); i += 7) {
    b[i] ^= 0x80;
    CHECK(checksum64(b.data(), b.size()) != h);
    b[i] ^= 0x80;
  }
  CHECK(checksum64(b.data(), b.size() - 1) != h);
  CHECK(checksum64(b.data(), b.size(), 1) != h);
  CHECK(checksum64(b.data(), b.size()) == h);
}
