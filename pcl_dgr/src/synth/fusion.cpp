// Fusion of depth frames: sparse projective TSDF (the 3DMatch recipe) or voxel averaging.
//
// TSDF: blocks of 8^3 voxels are allocated around every measurement (+-truncation along the ray),
// then each block is integrated against every frame in order, voxel by voxel, exactly like the
// dense GPU code of the 3DMatch toolbox (projective distance, nearest pixel, running average).
// Blocks are processed in parallel; each voxel sees the frames in a fixed order, so the result
// does not depend on the thread count.
#include <pcl_dgr/synth/parallel.h>

#include <pcl_dgr/synth/fusion.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pcl_dgr {
namespace synth {

namespace {

constexpr int kB = 8; // voxels per block edge
constexpr std::uint64_t kEmpty = ~0ull;

inline std::uint64_t packKey(int x, int y, int z)
{
  return (static_cast<std::uint64_t>(x + (1 << 20)) & 0x1FFFFF) << 42 |
         (static_cast<std::uint64_t>(y + (1 << 20)) & 0x1FFFFF) << 21 |
         (static_cast<std::uint64_t>(z + (1 << 20)) & 0x1FFFFF);
}
inline void unpackKey(std::uint64_t k, int& x, int& y, int& z)
{
  x = static_cast<int>((k >> 42) & 0x1FFFFF) - (1 << 20);
  y = static_cast<int>((k >> 21) & 0x1FFFFF) - (1 << 20);
  z = static_cast<int>(k & 0x1FFFFF) - (1 << 20);
}

/// Growable open-addressing set of 64-bit keys (insertion only).
class KeySet {
public:
  KeySet() : keys_(1 << 12, kEmpty), mask_((1 << 12) - 1) {}
  void insert(std::uint64_t k)
  {
    if (2 * (count_ + 1) > keys_.size())
      grow();
    std::uint64_t s = hash(k) & mask_;
    while (keys_[s] != kEmpty) {
      if (keys_[s] == k)
        return;
      s = (s + 1) & mask_;
    }
    keys_[s] = k;
    ++count_;
  }
  std::vector<std::uint64_t> sorted() const
  {
    std::vector<std::uint64_t> out;
    out.reserve(count_);
    for (std::uint64_t k : keys_)
      if (k != kEmpty)
        out.push_back(k);
    std::sort(out.begin(), out.end());
    return out;
  }

private:
  static std::uint64_t hash(std::uint64_t k)
  {
    k ^= k >> 33;
    k *= 0xC4CEB9FE1A85EC53ull;
    k ^= k >> 29;
    return k;
  }
  void grow()
  {
    std::vector<std::uint64_t> old;
    old.swap(keys_);
    keys_.assign(old.size() * 2, kEmpty);
    mask_ = keys_.size() - 1;
    count_ = 0;
    for (std::uint64_t k : old)
      if (k != kEmpty)
        insert(k);
  }
  std::vector<std::uint64_t> keys_;
  std::uint64_t mask_;
  std::size_t count_ = 0;
};

struct FrameGeom {
  Eigen::Matrix3f r; ///< reference -> frame
  Eigen::Vector3f t;
};

std::vector<Eigen::Vector3f> fuseTsdf(const std::vector<DepthFrame>& frames, const std::vector<Eigen::Matrix4d>& to_ref,
                                      const CameraIntrinsics& cam, const FusionParams& p)
{
  const double vox = p.voxel_size;
  const double trunc = p.truncation > 0 ? p.truncation : 5 * vox;
  const double block = kB * vox;
  const int W = cam.width, H = cam.height;
  const std::size_t nf = frames.size();

  // 1. Allocate the blocks near any measurement.
  KeySet set;
  const int stride = (cam.fx * block / p.max_depth >= 3.0) ? 2 : 1;
  const float inv_block = static_cast<float>(1.0 / block);
  for (std::size_t k = 0; k < nf; ++k) {
    const Eigen::Matrix3f R = to_ref[k].topLeftCorner<3, 3>().cast<float>();
    const Eigen::Vector3f t = to_ref[k].topRightCorner<3, 1>().cast<float>();
    std::uint64_t last = kEmpty;
    for (int v = 0; v < H; v += stride)
      for (int u = 0; u < W; u += stride) {
        const float z = frames[k].depth[static_cast<std::size_t>(v) * W + u];
        if (z <= 0 || z > p.max_depth)
          continue;
        const Eigen::Vector3f ray(static_cast<float>((u - cam.cx) / cam.fx), static_cast<float>((v - cam.cy) / cam.fy),
                                  1.0f);
        for (int s = -2; s <= 2; ++s) {
          const float zs = z + static_cast<float>(s * trunc / 2);
          if (zs <= 0)
            continue;
          const Eigen::Vector3f q = (R * (ray * zs) + t) * inv_block;
          const std::uint64_t key = packKey(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                                            static_cast<int>(std::floor(q.z())));
          if (key != last)
            set.insert(key);
          last = key;
        }
      }
  }
  const std::vector<std::uint64_t> keys = set.sorted();
  const std::size_t nb = keys.size();

  std::vector<FrameGeom> geom(nf);
  for (std::size_t k = 0; k < nf; ++k) {
    const Eigen::Matrix4d inv = to_ref[k].inverse();
    geom[k].r = inv.topLeftCorner<3, 3>().cast<float>();
    geom[k].t = inv.topRightCorner<3, 1>().cast<float>();
  }

  // 2. Integrate and 3. extract, block by block.
  const float fx = static_cast<float>(cam.fx), fy = static_cast<float>(cam.fy);
  const float cx = static_cast<float>(cam.cx), cy = static_cast<float>(cam.cy);
  const float ftrunc = static_cast<float>(trunc), fvox = static_cast<float>(vox);
  const float band = static_cast<float>(p.surface_band), min_w = static_cast<float>(p.min_weight);
  const float max_depth = static_cast<float>(p.max_depth);
  std::vector<std::vector<Eigen::Vector3f>> out(nb);
#pragma omp parallel for schedule(dynamic, 16) if (!detail::inParallel())
  for (std::int64_t b = 0; b < static_cast<std::int64_t>(nb); ++b) {
    float tsdf[kB * kB * kB];
    float weight[kB * kB * kB];
    std::fill(tsdf, tsdf + kB * kB * kB, 1.0f);
    std::fill(weight, weight + kB * kB * kB, 0.0f);
    int bx, by, bz;
    unpackKey(keys[b], bx, by, bz);
    const Eigen::Vector3f origin(bx * kB * fvox, by * kB * fvox, bz * kB * fvox);
    for (std::size_t k = 0; k < nf; ++k) {
      const FrameGeom& g = geom[k];
      // Cull blocks that project entirely outside the image or lie behind the camera.
      float umin = 1e30f, umax = -1e30f, vmin = 1e30f, vmax = -1e30f, zmax = -1e30f;
      bool behind = false;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3f corner =
            origin + Eigen::Vector3f((c & 1) ? kB * fvox : 0, (c & 2) ? kB * fvox : 0, (c & 4) ? kB * fvox : 0);
        const Eigen::Vector3f pc = g.r * corner + g.t;
        zmax = std::max(zmax, pc.z());
        if (pc.z() < 0.05f) {
          behind = true;
          continue;
        }
        const float uu = fx * pc.x() / pc.z() + cx, vv = fy * pc.y() / pc.z() + cy;
        umin = std::min(umin, uu);
        umax = std::max(umax, uu);
        vmin = std::min(vmin, vv);
        vmax = std::max(vmax, vv);
      }
      if (zmax < 0.05f)
        continue;
      if (!behind && (umax < -0.5f || vmax < -0.5f || umin > W - 0.5f || vmin > H - 0.5f))
        continue;
      const float* depth = frames[k].depth.data();
      const Eigen::Vector3f dx = g.r.col(0) * fvox, dy = g.r.col(1) * fvox, dz = g.r.col(2) * fvox;
      const Eigen::Vector3f p0 = g.r * origin + g.t;
      int idx = 0;
      for (int iz = 0; iz < kB; ++iz)
        for (int iy = 0; iy < kB; ++iy) {
          Eigen::Vector3f pc = p0 + dy * static_cast<float>(iy) + dz * static_cast<float>(iz);
          for (int ix = 0; ix < kB; ++ix, ++idx, pc += dx) {
            if (pc.z() <= 0.05f)
              continue;
            // Nearest pixel (the 3DMatch code rounds the projection as well).
            const float iz = 1.0f / pc.z();
            const float uu = fx * pc.x() * iz + cx + 0.5f, vv = fy * pc.y() * iz + cy + 0.5f;
            if (!(uu >= 0.0f && vv >= 0.0f))
              continue;
            const int ui = static_cast<int>(uu), vi = static_cast<int>(vv);
            if (ui >= W || vi >= H)
              continue;
            const float d = depth[vi * W + ui];
            if (d <= 0 || d > max_depth)
              continue;
            const float sdf = d - pc.z();
            if (sdf <= -ftrunc)
              continue;
            const float val = std::min(1.0f, sdf / ftrunc);
            const float w = weight[idx];
            tsdf[idx] = (tsdf[idx] * w + val) / (w + 1.0f);
            weight[idx] = w + 1.0f;
          }
        }
    }
    int idx = 0;
    for (int iz = 0; iz < kB; ++iz)
      for (int iy = 0; iy < kB; ++iy)
        for (int ix = 0; ix < kB; ++ix, ++idx)
          if (weight[idx] >= min_w && weight[idx] > 0 && std::abs(tsdf[idx]) < band)
            out[b].emplace_back(static_cast<float>((bx * kB + ix) * vox), static_cast<float>((by * kB + iy) * vox),
                                static_cast<float>((bz * kB + iz) * vox));
  }
  std::size_t total = 0;
  for (const auto& o : out)
    total += o.size();
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(total);
  for (const auto& o : out)
    pts.insert(pts.end(), o.begin(), o.end());
  return pts;
}

std::vector<Eigen::Vector3f> fuseAverage(const std::vector<DepthFrame>& frames,
                                         const std::vector<Eigen::Matrix4d>& to_ref, const CameraIntrinsics& cam,
                                         const FusionParams& p)
{
  const double inv = 1.0 / p.voxel_size;
  std::vector<std::pair<std::uint64_t, Eigen::Vector3f>> samples;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Eigen::Matrix3f R = to_ref[k].topLeftCorner<3, 3>().cast<float>();
    const Eigen::Vector3f t = to_ref[k].topRightCorner<3, 1>().cast<float>();
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const float z = frames[k].depth[static_cast<std::size_t>(v) * cam.width + u];
        if (z <= 0 || z > p.max_depth)
          continue;
        const Eigen::Vector3f q = R * Eigen::Vector3f(static_cast<float>((u - cam.cx) * z / cam.fx),
                                                      static_cast<float>((v - cam.cy) * z / cam.fy), z) +
                                  t;
        samples.push_back({packKey(static_cast<int>(std::floor(q.x() * inv)), static_cast<int>(std::floor(q.y() * inv)),
                                   static_cast<int>(std::floor(q.z() * inv))),
                           q});
      }
  }
  // Stable sort: the summation order inside a voxel is the frame/pixel order.
  std::stable_sort(samples.begin(), samples.end(),
                   [](const std::pair<std::uint64_t, Eigen::Vector3f>& a,
                      const std::pair<std::uint64_t, Eigen::Vector3f>& b) { return a.first < b.first; });
  std::vector<Eigen::Vector3f> pts;
  for (std::size_t i = 0; i < samples.size();) {
    std::size_t j = i;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    while (j < samples.size() && samples[j].first == samples[i].first)
      sum += samples[j++].second.cast<double>();
    if (static_cast<double>(j - i) >= p.min_weight)
      pts.push_back((sum / static_cast<double>(j - i)).cast<float>());
    i = j;
  }
  return pts;
}

} // namespace

std::vector<Eigen::Vector3f> fuseFrames(const std::vector<DepthFrame>& frames,
                                        const std::vector<Eigen::Matrix4d>& to_ref, const CameraIntrinsics& cam,
                                        const FusionParams& p)
{
  if (frames.size() != to_ref.size())
    throw std::invalid_argument("fuseFrames: one pose per frame is required");
  if (!(p.voxel_size > 0))
    throw std::invalid_argument("fuseFrames: voxel_size must be positive");
  for (const DepthFrame& f : frames)
    if (f.width != cam.width || f.height != cam.height)
      throw std::invalid_argument("fuseFrames: frame size differs from intrinsics");
  if (frames.empty())
    return {};
  return p.method == FusionMethod::Tsdf ? fuseTsdf(frames, to_ref, cam, p) : fuseAverage(frames, to_ref, cam, p);
}

} // namespace synth
} // namespace pcl_dgr
