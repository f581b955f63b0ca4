// Spatial hash and overlap ratio.
#include <pcl_dgr/synth/overlap.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace pcl_dgr {
namespace synth {

namespace {

constexpr std::uint64_t kEmpty = ~0ull;

inline std::uint64_t cellKey(int x, int y, int z)
{
  // 21 bits per axis (about +-26 km at 2.5 cm cells); bit 63 stays 0 so kEmpty never occurs.
  return (static_cast<std::uint64_t>(x + (1 << 20)) & 0x1FFFFF) << 42 |
         (static_cast<std::uint64_t>(y + (1 << 20)) & 0x1FFFFF) << 21 |
         (static_cast<std::uint64_t>(z + (1 << 20)) & 0x1FFFFF);
}

inline std::uint64_t slotHash(std::uint64_t k)
{
  k ^= k >> 33;
  k *= 0xFF51AFD7ED558CCDull;
  k ^= k >> 33;
  return k;
}

} // namespace

PointGrid::PointGrid(const std::vector<Eigen::Vector3f>& points, double cell)
    : cell_(cell), inv_cell_(static_cast<float>(1.0 / cell))
{
  if (!(cell > 0))
    throw std::invalid_argument("PointGrid: cell must be positive");
  const std::size_t n = points.size();
  std::vector<std::pair<std::uint64_t, std::uint32_t>> order(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = points[i];
    order[i] = {cellKey(static_cast<int>(std::floor(p.x() * inv_cell_)),
                        static_cast<int>(std::floor(p.y() * inv_cell_)),
                        static_cast<int>(std::floor(p.z() * inv_cell_))),
                static_cast<std::uint32_t>(i)};
  }
  std::sort(order.begin(), order.end());
  points_.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    points_[i] = points[order[i].second];
  std::size_t cells = 0;
  for (std::size_t i = 0; i < n; ++i)
    cells += (i == 0 || order[i].first != order[i - 1].first);
  std::size_t cap = 16;
  while (cap < 2 * cells)
    cap <<= 1;
  mask_ = cap - 1;
  keys_.assign(cap, kEmpty);
  begin_.assign(cap, 0);
  end_.assign(cap, 0);
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    while (j < n && order[j].first == order[i].first)
      ++j;
    std::uint64_t s = slotHash(order[i].first) & mask_;
    while (keys_[s] != kEmpty)
      s = (s + 1) & mask_;
    keys_[s] = order[i].first;
    begin_[s] = static_cast<std::uint32_t>(i);
    end_[s] = static_cast<std::uint32_t>(j);
    i = j;
  }
}

std::int64_t PointGrid::find(std::uint64_t key) const
{
  if (keys_.empty())
    return -1;
  std::uint64_t s = slotHash(key) & mask_;
  while (true) {
    const std::uint64_t k = keys_[s];
    if (k == key)
      return static_cast<std::int64_t>(s);
    if (k == kEmpty)
      return -1;
    s = (s + 1) & mask_;
  }
}

template <class F>
void PointGrid::visit(const Eigen::Vector3f& q, float radius, F&& f) const
{
  const float gx = q.x() * inv_cell_, gy = q.y() * inv_cell_, gz = q.z() * inv_cell_;
  const int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy)),
            iz = static_cast<int>(std::floor(gz));
  const float r = radius * inv_cell_;
  // Neighbour cells along an axis are needed only when q is within the radius of that face.
  const int lx = (gx - ix) < r ? -1 : 0, hx = (ix + 1 - gx) < r ? 1 : 0;
  const int ly = (gy - iy) < r ? -1 : 0, hy = (iy + 1 - gy) < r ? 1 : 0;
  const int lz = (gz - iz) < r ? -1 : 0, hz = (iz + 1 - gz) < r ? 1 : 0;
  // Own cell first: most queries end there.
  {
    const std::int64_t s = find(cellKey(ix, iy, iz));
    if (s >= 0 && !f(begin_[s], end_[s]))
      return;
  }
  for (int dx = lx; dx <= hx; ++dx)
    for (int dy = ly; dy <= hy; ++dy)
      for (int dz = lz; dz <= hz; ++dz) {
        if (dx == 0 && dy == 0 && dz == 0)
          continue;
        const std::int64_t s = find(cellKey(ix + dx, iy + dy, iz + dz));
        if (s >= 0 && !f(begin_[s], end_[s]))
          return;
      }
}

bool PointGrid::hasNeighbour(const Eigen::Vector3f& q, float radius) const
{
  const float r2 = radius * radius;
  bool found = false;
  visit(q, radius, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t i = b; i < e; ++i)
      if ((points_[i] - q).squaredNorm() <= r2) {
        found = true;
        return false;
      }
    return true;
  });
  return found;
}

float PointGrid::nearestDistance(const Eigen::Vector3f& q, float max_radius) const
{
  float best = max_radius * max_radius;
  bool found = false;
  visit(q, max_radius, [&](std::uint32_t b, std::uint32_t e) {
    for (std::uint32_t i = b; i < e; ++i) {
      const float d2 = (points_[i] - q).squaredNorm();
      if (d2 <= best) {
        best = d2;
        found = true;
      }
    }
    return true;
  });
  return found ? std::sqrt(best) : std::numeric_limits<float>::infinity();
}

double computeOverlap(const std::vector<Eigen::Vector3f>& source, const PointGrid& target, const Eigen::Matrix4d& T,
                      double threshold, std::size_t stride)
{
  if (source.empty())
    return 0.0;
  if (threshold > target.cell() * (1 + 1e-6))
    throw std::invalid_argument("computeOverlap: threshold larger than the grid cell");
  stride = std::max<std::size_t>(1, stride);
  const Eigen::Matrix3f R = T.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = T.topRightCorner<3, 1>().cast<float>();
  const float thr = static_cast<float>(threshold);
  std::size_t hits = 0, tested = 0;
  for (std::size_t i = 0; i < source.size(); i += stride) {
    ++tested;
    hits += target.hasNeighbour(R * source[i] + t, thr);
  }
  return static_cast<double>(hits) / static_cast<double>(tested);
}

double computeOverlap(const std::vector<Eigen::Vector3f>& source, const std::vector<Eigen::Vector3f>& target,
                      const Eigen::Matrix4d& T, double threshold)
{
  const PointGrid grid(target, threshold);
  return computeOverlap(source, grid, T, threshold, 1);
}

} // namespace synth
} // namespace pcl_dgr
