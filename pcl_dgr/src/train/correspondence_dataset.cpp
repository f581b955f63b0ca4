#include <pcl_dgr/train/correspondence_dataset.h>

#include <pcl_dgr/frontend/cloud_scale.h>
#include <pcl_dgr/frontend/dominant_plane.h>

#include <pcl_dgr/core/random.h>
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/synth/dataset.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
#include <pcl/common/point_tests.h>
#include <fstream>
#include <map>
#include <memory>

namespace pcl_dgr {
namespace train {

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Prepared = frontend::FrontEndCloud<pcl::PointXYZ>;

std::vector<Eigen::Vector3f> positionsOf(const pcl::PointCloud<pcl::PointXYZ>& cloud)
{
  std::vector<Eigen::Vector3f> p;
  p.reserve(cloud.size());
  for (const auto& q : cloud)
    p.push_back(q.getVector3fMap());
  return p;
}

CorrespondenceSet matchPrepared(const Prepared& src, const Prepared& tgt, const frontend::FrontEndOptions& options)
{
  std::vector<char> src_valid = src.valid, tgt_valid = tgt.valid;
  if (options.exclude_dominant_plane) { // as pcl::DGRRegistration matches (register_pair.cpp)
    const double thickness = options.dominant_plane_distance_factor * options.voxel_size;
    frontend::excludeDominantPlane(positionsOf(*src.voxels), thickness, src_valid);
    frontend::excludeDominantPlane(positionsOf(*tgt.voxels), thickness, tgt_valid);
  }
  const frontend::FeatureMatches m =
      frontend::matchFeatures(src.descriptors, tgt.descriptors, &src_valid, &tgt_valid, options.matching());
  CorrespondenceSet set;
  set.source.resize(3, static_cast<Eigen::Index>(m.size()));
  set.target.resize(3, static_cast<Eigen::Index>(m.size()));
  for (std::size_t k = 0; k < m.size(); ++k) {
    set.source.col(static_cast<Eigen::Index>(k)) = (*src.voxels)[m.source[k]].getVector3fMap();
    set.target.col(static_cast<Eigen::Index>(k)) = (*tgt.voxels)[m.target[k]].getVector3fMap();
  }
  return set;
}

Cloud::Ptr toCloud(const std::vector<Eigen::Vector3f>& points)
{
  auto c = pcl::make_shared<Cloud>();
  c->reserve(points.size());
  for (const auto& p : points)
    c->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return c;
}

constexpr char kMagic[8] = {'P', 'D', 'G', 'R', 'C', 'O', 'R', 'R'};
constexpr std::uint32_t kVersion = 2;

template <typename T>
void put(std::ofstream& out, const T& v)
{
  out.write(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
void get(std::ifstream& in, T& v, const std::string& path)
{
  in.read(reinterpret_cast<char*>(&v), sizeof(T));
  if (!in)
    throw io::IoError("'" + path + "' is truncated");
}

} // namespace

std::vector<char> CorrespondenceSet::labels(double radius) const
{
  const Eigen::Matrix3f R = ground_truth.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = ground_truth.topRightCorner<3, 1>().cast<float>();
  const float r2 = static_cast<float>(radius * radius);
  std::vector<char> out(size());
  for (std::size_t i = 0; i < size(); ++i)
    out[i] =
        (R * source.col(static_cast<Eigen::Index>(i)) + t - target.col(static_cast<Eigen::Index>(i))).squaredNorm() <
        r2;
  return out;
}

double CorrespondenceSet::inlierRatio(double radius) const
{
  const std::vector<char> l = labels(radius);
  std::size_t n = 0;
  for (char c : l)
    n += c ? 1 : 0;
  return l.empty() ? 0.0 : static_cast<double>(n) / l.size();
}

std::vector<CorrespondenceSet> buildFromPairs(const std::vector<io::RegistrationPair>& pairs,
                                              const frontend::FrontEndOptions& front_end, double scale,
                                              const DatasetProgress& progress)
{
  std::map<std::string, Cloud::Ptr> raw;
  auto load = [&](const std::string& path) {
    auto it = raw.find(path);
    if (it == raw.end())
      it = raw.emplace(path, io::loadPointCloud<pcl::PointXYZ>(path)).first;
    return it->second;
  };
  std::map<std::pair<std::string, double>, std::shared_ptr<Prepared>> prepared;
  auto prepare = [&](const std::string& path, double s) {
    auto it = prepared.find({path, s});
    if (it != prepared.end())
      return it->second;
    Cloud::Ptr c = pcl::make_shared<Cloud>(*load(path));
    if (s != 1.0)
      for (auto& p : c->points)
        p.getVector3fMap() *= static_cast<float>(s);
    auto pc = std::make_shared<Prepared>(frontend::prepareCloud<pcl::PointXYZ>(c, front_end));
    prepared.emplace(std::make_pair(path, s), pc);
    return pc;
  };
  std::vector<CorrespondenceSet> sets;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const auto& p = pairs[i];
    double s = scale;
    if (scale == kAutomaticScale) {
      // As the inference chooses it, with the training voxel in the network's place: rooms near
      // it stay unscaled.
      frontend::VoxelChoice choice;
      choice.preferred_voxel = front_end.voxel_size;
      const double voxel = frontend::chooseVoxelSize(frontend::measureCloudScale(*load(p.source_path)),
                                                     frontend::measureCloudScale(*load(p.target_path)), choice);
      if (!(voxel > 0.0))
        throw std::runtime_error("no voxel size can be read off " + p.source_path + " and " + p.target_path);
      // Rounded to 1 % so that the views of one object share their prepared clouds.
      s = std::exp(std::round(std::log(front_end.voxel_size / voxel) * 100.0) / 100.0);
    }
    CorrespondenceSet set = matchPrepared(*prepare(p.source_path, s), *prepare(p.target_path, s), front_end);
    set.name = p.name;
    set.ground_truth = p.ground_truth;
    set.ground_truth.topRightCorner<3, 1>() *= s;
    sets.push_back(std::move(set));
    if (progress)
      progress(i + 1, pairs.size());
  }
  return sets;
}

std::vector<CorrespondenceSet> buildFromSynthetic(const synth::Dataset& dataset,
                                                  const frontend::FrontEndOptions& front_end,
                                                  const DatasetProgress& progress)
{
  std::vector<std::shared_ptr<Prepared>> prepared(dataset.fragments.size());
  std::vector<char> needed(dataset.fragments.size(), 0);
  for (const auto& p : dataset.pairs)
    needed[static_cast<std::size_t>(p.source)] = needed[static_cast<std::size_t>(p.target)] = 1;
  std::size_t done = 0, total = dataset.pairs.size();
  for (std::size_t f = 0; f < dataset.fragments.size(); ++f)
    if (needed[f])
      prepared[f] = std::make_shared<Prepared>(
          frontend::prepareCloud<pcl::PointXYZ>(toCloud(dataset.fragments[f].points), front_end));
  std::vector<CorrespondenceSet> sets;
  for (const auto& p : dataset.pairs) {
    const auto& fs = dataset.fragments[static_cast<std::size_t>(p.source)];
    const auto& ft = dataset.fragments[static_cast<std::size_t>(p.target)];
    CorrespondenceSet set = matchPrepared(*prepared[static_cast<std::size_t>(p.source)],
                                          *prepared[static_cast<std::size_t>(p.target)], front_end);
    set.name =
        "synth_s" + std::to_string(fs.scene) + "_f" + std::to_string(fs.index) + "->f" + std::to_string(ft.index);
    set.ground_truth = p.transform;
    set.overlap = p.overlap;
    sets.push_back(std::move(set));
    if (progress)
      progress(++done, total);
  }
  return sets;
}

std::vector<CorrespondenceSet> buildFromScanCrops(const std::string& scan_path, int num_pairs, double crop_size,
                                                  const frontend::FrontEndOptions& front_end, std::uint64_t seed)
{
  const Cloud::Ptr scan = io::loadPointCloud<pcl::PointXYZ>(scan_path);
  // Drop non-returns (exact zeros) and non-finite points.
  std::vector<Eigen::Vector3f> pts;
  for (const auto& p : scan->points)
    if (pcl::isFinite(p) && p.getVector3fMap().squaredNorm() > 0.0f)
      pts.push_back(p.getVector3fMap());
  std::vector<CorrespondenceSet> sets;
  if (pts.size() < 100)
    return sets;
  for (int k = 0; k < num_pairs; ++k) {
    core::CounterRng rng(seed, static_cast<std::uint64_t>(k));
    const Eigen::Vector3f centre = pts[rng.uniformIndex(pts.size())];
    // Second crop shifted by up to 0.6 crop sizes: overlaps from roughly 40 % to 100 %.
    Eigen::Vector3f shift(static_cast<float>(2 * rng.uniform() - 1), static_cast<float>(2 * rng.uniform() - 1), 0.0f);
    shift *= static_cast<float>(0.6 * crop_size / std::sqrt(2.0));
    const float half = static_cast<float>(0.5 * crop_size);
    const double keep_a = 0.5 + 0.4 * rng.uniform(), keep_b = 0.5 + 0.4 * rng.uniform();
    auto crop = [&](const Eigen::Vector3f& c, double keep, std::uint64_t stream) {
      core::CounterRng r(seed ^ 0xC0FFEEull, stream);
      auto out = pcl::make_shared<Cloud>();
      for (const auto& p : pts)
        if ((p - c).cwiseAbs().head<2>().maxCoeff() < half && r.uniform() < keep)
          out->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
      return out;
    };
    Cloud::Ptr a = crop(centre, keep_a, 2 * static_cast<std::uint64_t>(k));
    Cloud::Ptr b = crop(centre + shift, keep_b, 2 * static_cast<std::uint64_t>(k) + 1);
    if (a->size() < 500 || b->size() < 500)
      continue;
    // Move b to a frame of its own: the ground truth maps a into it.
    Eigen::Matrix4d motion = Eigen::Matrix4d::Identity();
    motion.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd(2 * M_PI * rng.uniform(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    motion.topRightCorner<3, 1>() = -motion.topLeftCorner<3, 3>() * (centre + shift).cast<double>();
    for (auto& p : b->points)
      p.getVector3fMap() =
          (motion.topLeftCorner<3, 3>() * p.getVector3fMap().cast<double>() + motion.topRightCorner<3, 1>())
              .cast<float>();
    const Prepared pa = frontend::prepareCloud<pcl::PointXYZ>(a, front_end);
    const Prepared pb = frontend::prepareCloud<pcl::PointXYZ>(b, front_end);
    CorrespondenceSet set = matchPrepared(pa, pb, front_end);
    set.name = "crop" + std::to_string(k);
    set.ground_truth = motion;
    sets.push_back(std::move(set));
  }
  return sets;
}

void saveCorrespondenceSets(const std::string& path, const std::vector<CorrespondenceSet>& sets,
                            const std::string& front_end_signature)
{
  std::ofstream out(path, std::ios::binary);
  if (!out)
    throw io::IoError("cannot write '" + path + "'");
  out.write(kMagic, 8);
  put(out, kVersion);
  put(out, static_cast<std::uint32_t>(front_end_signature.size()));
  out.write(front_end_signature.data(), static_cast<std::streamsize>(front_end_signature.size()));
  put(out, static_cast<std::uint64_t>(sets.size()));
  for (const auto& s : sets) {
    put(out, static_cast<std::uint32_t>(s.name.size()));
    out.write(s.name.data(), static_cast<std::streamsize>(s.name.size()));
    put(out, static_cast<std::uint64_t>(s.size()));
    out.write(reinterpret_cast<const char*>(s.source.data()),
              static_cast<std::streamsize>(sizeof(float) * 3 * s.size()));
    out.write(reinterpret_cast<const char*>(s.target.data()),
              static_cast<std::streamsize>(sizeof(float) * 3 * s.size()));
    out.write(reinterpret_cast<const char*>(s.ground_truth.data()), sizeof(double) * 16);
    put(out, s.overlap);
  }
  if (!out)
    throw io::IoError("failed writing '" + path + "'");
}

std::vector<CorrespondenceSet> loadCorrespondenceSets(const std::string& path, const std::string& front_end_signature)
{
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw io::IoError("cannot open '" + path + "'");
  char magic[8];
  in.read(magic, 8);
  if (!in || std::memcmp(magic, kMagic, 8) != 0)
    throw io::IoError("'" + path + "' is not a pcl_dgr correspondence cache");
  std::uint32_t version = 0;
  get(in, version, path);
  if (version != kVersion)
    throw io::IoError("'" + path + "' has cache version " + std::to_string(version) + ", expected " +
                      std::to_string(kVersion));
  std::uint32_t signature_length = 0;
  get(in, signature_length, path);
  if (signature_length > 4096)
    throw io::IoError("'" + path + "' is corrupt (front-end signature length " + std::to_string(signature_length) +
                      ")");
  std::string signature(signature_length, '\0');
  in.read(&signature[0], signature_length);
  if (!in)
    throw io::IoError("'" + path + "' is truncated");
  if (signature != front_end_signature)
    throw io::IoError("'" + path + "' was built by another front end (" + signature + ") than this run's (" +
                      front_end_signature + "): delete it to rebuild");
  std::uint64_t count = 0;
  get(in, count, path);
  std::vector<CorrespondenceSet> sets;
  for (std::uint64_t i = 0; i < count; ++i) {
    CorrespondenceSet s;
    std::uint32_t len = 0;
    get(in, len, path);
    if (len > 4096)
      throw io::IoError("'" + path + "' is corrupt (name length " + std::to_string(len) + ")");
    s.name.resize(len);
    in.read(&s.name[0], len);
    std::uint64_t n = 0;
    get(in, n, path);
    if (n > (1u << 26))
      throw io::IoError("'" + path + "' is corrupt (set size " + std::to_string(n) + ")");
    s.source.resize(3, static_cast<Eigen::Index>(n));
    s.target.resize(3, static_cast<Eigen::Index>(n));
    in.read(reinterpret_cast<char*>(s.source.data()), static_cast<std::streamsize>(sizeof(float) * 3 * n));
    in.read(reinterpret_cast<char*>(s.target.data()), static_cast<std::streamsize>(sizeof(float) * 3 * n));
    in.read(reinterpret_cast<char*>(s.ground_truth.data()), sizeof(double) * 16);
    get(in, s.overlap, path);
    sets.push_back(std::move(s));
  }
  return sets;
}

} // namespace train
} // namespace pcl_dgr
