#include <pcl_dgr/core/radius_grid.h>

#include "../cell_hash.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace pcl_dgr {
namespace core {

namespace {

// Clamped so that absurd but finite coordinates cannot overflow the integer cell index.
std::int64_t cellIndex(double v, double size)
{
  return static_cast<std::int64_t>(std::floor(std::max(-1e15, std::min(1e15, v / size))));
}

} // namespace

std::uint64_t RadiusGrid::hash(const Cell& c) { return pcl_dgr::detail::hashCell3(c.x, c.y, c.z); }

RadiusGrid::RadiusGrid(const Eigen::Matrix3Xd& points, double radius) : radius_(radius)
{
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw std::invalid_argument("RadiusGrid: radius must be a positive number");
  struct Entry {
    Cell cell;
    int index;
  };
  std::vector<Entry> entries; // in input order, which each cell keeps (the tie rule compares indices anyway)
  entries.reserve(static_cast<std::size_t>(points.cols()));
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    if (points.col(i).allFinite())
      entries.push_back(
          {{cellIndex(points(0, i), radius), cellIndex(points(1, i), radius), cellIndex(points(2, i), radius)},
           static_cast<int>(i)});
  points_.resize(entries.size());
  indices_.resize(entries.size());
  stored_at_.assign(static_cast<std::size_t>(points.cols()), kNoBlock);
  if (entries.empty())
    return;

  Cell hi = entries.front().cell;
  lo_ = hi;
  for (const Entry& e : entries) {
    lo_ = {std::min(lo_.x, e.cell.x), std::min(lo_.y, e.cell.y), std::min(lo_.z, e.cell.z)};
    hi = {std::max(hi.x, e.cell.x), std::max(hi.y, e.cell.y), std::max(hi.z, e.cell.z)};
  }
  size_ = {hi.x - lo_.x + 1, hi.y - lo_.y + 1, hi.z - lo_.z + 1};
  // Dense when the box has at most 16 cells per point (and 2^24 cells in all): a few MB at most.
  const double box = static_cast<double>(size_.x) * static_cast<double>(size_.y) * static_cast<double>(size_.z);
  dense_ = box <= std::min(16.0 * static_cast<double>(entries.size()) + 4096.0, 16777216.0);
  if (dense_) {
    offsets_.assign(static_cast<std::size_t>(box) + 1, 0);
    for (const Entry& e : entries)
      ++offsets_[static_cast<std::size_t>(((e.cell.z - lo_.z) * size_.y + (e.cell.y - lo_.y)) * size_.x +
                                          (e.cell.x - lo_.x)) +
                 1];
    std::partial_sum(offsets_.begin(), offsets_.end(), offsets_.begin());
    std::vector<std::uint32_t> fill(offsets_.begin(), offsets_.end() - 1);
    for (const Entry& e : entries) {
      const std::size_t k =
          static_cast<std::size_t>(((e.cell.z - lo_.z) * size_.y + (e.cell.y - lo_.y)) * size_.x + (e.cell.x - lo_.x));
      points_[fill[k]] = points.col(e.index);
      stored_at_[static_cast<std::size_t>(e.index)] = fill[k];
      indices_[fill[k]++] = e.index;
    }
    return;
  }
  // Blocks of 4 x 4 x 4 cells: points grouped by block, then by cell inside it, input order within a cell.
  auto blockOf = [](const Cell& c) { return Cell{c.x >> 2, c.y >> 2, c.z >> 2}; };
  auto local = [](const Cell& c) { return static_cast<std::uint32_t>(((c.z & 3) * 4 + (c.y & 3)) * 4 + (c.x & 3)); };
  std::stable_sort(entries.begin(), entries.end(), [&](const Entry& a, const Entry& b) {
    const Cell ba = blockOf(a.cell), bb = blockOf(b.cell);
    if (ba.x != bb.x)
      return ba.x < bb.x;
    if (ba.y != bb.y)
      return ba.y < bb.y;
    if (ba.z != bb.z)
      return ba.z < bb.z;
    return local(a.cell) < local(b.cell);
  });
  for (std::size_t k = 0; k < entries.size(); ++k) {
    points_[k] = points.col(entries[k].index);
    indices_[k] = entries[k].index;
    stored_at_[static_cast<std::size_t>(entries[k].index)] = static_cast<std::uint32_t>(k);
  }
  std::size_t num_blocks = 0;
  for (std::size_t k = 0; k < entries.size(); ++k)
    num_blocks += (k == 0 || !(blockOf(entries[k].cell) == blockOf(entries[k - 1].cell))) ? 1 : 0;
  std::size_t capacity = 16;
  while (capacity < 2 * num_blocks)
    capacity *= 2;
  blocks_.assign(capacity, BlockSlot{});
  mask_ = capacity - 1;
  block_offsets_.reserve(num_blocks * 65);
  for (std::size_t k = 0; k < entries.size();) {
    const Cell block = blockOf(entries[k].cell);
    const std::size_t first = block_offsets_.size();
    block_offsets_.resize(first + 65, 0);
    std::size_t e = k;
    for (; e < entries.size() && blockOf(entries[e].cell) == block; ++e)
      ++block_offsets_[first + local(entries[e].cell) + 1];
    block_offsets_[first] = static_cast<std::uint32_t>(k);
    for (std::size_t l = 1; l <= 64; ++l)
      block_offsets_[first + l] += block_offsets_[first + l - 1];
    std::uint64_t s = hash(block) & mask_;
    while (blocks_[s].offsets != kNoBlock)
      s = (s + 1) & mask_;
    blocks_[s].block = block;
    blocks_[s].offsets = static_cast<std::uint32_t>(first);
    k = e;
  }
}

RadiusGrid::Range RadiusGrid::find(const Cell& c) const
{
  if (dense_) {
    const std::int64_t x = c.x - lo_.x, y = c.y - lo_.y, z = c.z - lo_.z;
    if (x < 0 || y < 0 || z < 0 || x >= size_.x || y >= size_.y || z >= size_.z)
      return {};
    const std::size_t k = static_cast<std::size_t>((z * size_.y + y) * size_.x + x);
    return {offsets_[k], offsets_[k + 1]};
  }
  const Cell block{c.x >> 2, c.y >> 2, c.z >> 2};
  for (std::uint64_t s = hash(block) & mask_;; s = (s + 1) & mask_) {
    const BlockSlot& slot = blocks_[s];
    if (slot.offsets == kNoBlock)
      return {};
    if (slot.block == block) {
      const std::size_t l = slot.offsets + static_cast<std::size_t>(((c.z & 3) * 4 + (c.y & 3)) * 4 + (c.x & 3));
      return {block_offsets_[l], block_offsets_[l + 1]};
    }
  }
}

int RadiusGrid::nearest(const Eigen::Vector3d& query, double* squared_distance) const
{
  if (!query.allFinite() || points_.empty())
    return -1;
  const Cell c{cellIndex(query.x(), radius_), cellIndex(query.y(), radius_), cellIndex(query.z(), radius_)};
  if (dense_)
    return nearestDense(query, c, radius_ * radius_, -1, squared_distance);
  return nearestIn(
      query, c, [&](const Cell& n) { return find(n); }, radius_ * radius_, -1, squared_distance);
}

void RadiusGrid::faceGaps(const Eigen::Vector3d& query, const Cell& c, double* below, double* above) const
{
  const std::int64_t cell[3] = {c.x, c.y, c.z};
  for (int a = 0; a < 3; ++a) {
    const double lo = static_cast<double>(cell[a]) * radius_;
    below[a] = (query[a] - lo) * (query[a] - lo);
    above[a] = (lo + radius_ - query[a]) * (lo + radius_ - query[a]);
  }
}

int RadiusGrid::nearestDense(const Eigen::Vector3d& query, const Cell& c, double best, int best_index,
                             double* squared_distance) const
{
  // The three cells x-1, x, x+1 of a row are adjacent in the dense layout: one range per row,
  // scanned whole (about 50 points over the 9 rows of a 3DMatch scan at 2 voxels), which measured
  // faster than pruning cell by cell. Rows are pruned by their distance in y and z.
  // With a known point the x neighbours join a row only when its distance can reach them.
  double below[3], above[3];
  faceGaps(query, c, below, above);
  const bool bounded = best_index >= 0;
  const double reach = best * (1.0 + 1e-9); // slack for the rounding of cell faces and cell assignment
  const std::int64_t x = c.x - lo_.x, y = c.y - lo_.y, z = c.z - lo_.z;
  const std::int64_t x0 = std::max<std::int64_t>(bounded && below[0] > reach ? x : x - 1, 0);
  const std::int64_t x1 = std::min<std::int64_t>(bounded && above[0] > reach ? x : x + 1, size_.x - 1);
  if (x0 > x1) {
    if (best_index >= 0 && squared_distance)
      *squared_distance = best;
    return best_index;
  }
  auto scanRow = [&](std::int64_t ry, std::int64_t rz) {
    if (ry < 0 || rz < 0 || ry >= size_.y || rz >= size_.z)
      return;
    const std::size_t row = static_cast<std::size_t>((rz * size_.y + ry) * size_.x);
    const std::uint32_t begin = offsets_[row + static_cast<std::size_t>(x0)],
                        end = offsets_[row + static_cast<std::size_t>(x1) + 1];
    for (std::uint32_t k = begin; k < end; ++k) {
      const double d2 = (points_[k] - query).squaredNorm();
      const int i = indices_[k];
      // Selects, not branches: which candidate wins is unpredictable.
      const bool better = (d2 < best) | ((d2 == best) & (i < best_index));
      best = better ? d2 : best;
      best_index = better ? i : best_index;
    }
  };
  scanRow(y, z);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dz = -1; dz <= 1; ++dz) {
      if (dy == 0 && dz == 0)
        continue;
      const double gap = (dy < 0 ? below[1] : dy > 0 ? above[1] : 0.0) + (dz < 0 ? below[2] : dz > 0 ? above[2] : 0.0);
      if (gap > best * (1.0 + 1e-9))
        continue;
      scanRow(y + dy, z + dz);
    }
  if (best_index >= 0 && squared_distance)
    *squared_distance = best;
  return best_index;
}

int RadiusGrid::nearest(const Eigen::Vector3d& query, Cursor& cursor, double* squared_distance) const
{
  return nearestWithCursor(query, cursor, radius_ * radius_, -1, squared_distance);
}

int RadiusGrid::nearest(const Eigen::Vector3d& query, int known, Cursor& cursor, double* squared_distance) const
{
  double best = radius_ * radius_;
  int best_index = -1;
  if (known >= 0 && static_cast<std::size_t>(known) < stored_at_.size() &&
      stored_at_[static_cast<std::size_t>(known)] != kNoBlock && query.allFinite()) {
    // Computed as the scans compute it, so that the known point ties with itself exactly.
    const double d2 = (points_[stored_at_[static_cast<std::size_t>(known)]] - query).squaredNorm();
    if (d2 < best) {
      best = d2;
      best_index = known;
    }
  }
  return nearestWithCursor(query, cursor, best, best_index, squared_distance);
}

int RadiusGrid::nearestWithCursor(const Eigen::Vector3d& query, Cursor& cursor, double best, int best_index,
                                  double* squared_distance) const
{
  if (!query.allFinite() || points_.empty())
    return -1;
  const Cell c{cellIndex(query.x(), radius_), cellIndex(query.y(), radius_), cellIndex(query.z(), radius_)};
  if (dense_) // no lookups to cache
    return nearestDense(query, c, best, best_index, squared_distance);
  auto cached = [&](const Cell& n) {
    const std::uint64_t slot = (static_cast<std::uint64_t>(n.x) * 7u + static_cast<std::uint64_t>(n.y) * 31u +
                                static_cast<std::uint64_t>(n.z)) &
                               127u;
    Cursor::Entry& e = cursor.entries_[slot];
    if (!e.used || !(e.cell == n)) {
      e.cell = n;
      e.range = find(n);
      e.used = true;
    }
    return e.range;
  };
  return nearestIn(query, c, cached, best, best_index, squared_distance);
}

template <typename Lookup>
int RadiusGrid::nearestIn(const Eigen::Vector3d& query, const Cell& c, Lookup&& lookup, double best, int best_index,
                          double* squared_distance) const
{
  double below[3], above[3];
  faceGaps(query, c, below, above);
  auto scan = [&](Range r) {
    for (std::uint32_t k = r.begin; k < r.end; ++k) {
      const double d2 = (points_[k] - query).squaredNorm();
      const int i = indices_[k];
      if (d2 < best || (d2 == best && best_index >= 0 && i < best_index)) {
        best = d2;
        best_index = i;
      }
    }
  };
  scan(lookup(c));
  // Any point within the radius lies in one of the 27 cells around the query's cell; a neighbour
  // whose nearest face is farther than the best so far cannot improve it (equal may still tie).
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        if (dx == 0 && dy == 0 && dz == 0)
          continue;
        const double gap = (dx < 0   ? below[0]
                            : dx > 0 ? above[0]
                                     : 0.0) +
                           (dy < 0   ? below[1]
                            : dy > 0 ? above[1]
                                     : 0.0) +
                           (dz < 0   ? below[2]
                            : dz > 0 ? above[2]
                                     : 0.0);
        if (gap > best * (1.0 + 1e-9)) // slack for the rounding of cell faces and cell assignment
          continue;
        scan(lookup(Cell{c.x + dx, c.y + dy, c.z + dz}));
      }
  if (best_index >= 0 && squared_distance)
    *squared_distance = best;
  return best_index;
}

std::vector<int> RadiusGrid::cellOrder(const Eigen::Matrix3Xd& queries) const
{
  if (dense_) {
    // A counting sort by the dense cell index (queries outside the box, then non-finite ones,
    // last): a comparison sort cost ICP at 5 cm a twentieth of its time.
    const std::size_t box = offsets_.size() - 1;
    std::vector<std::size_t> key(static_cast<std::size_t>(queries.cols()));
    std::vector<std::uint32_t> start(box + 3, 0);
    for (Eigen::Index i = 0; i < queries.cols(); ++i) {
      std::size_t k = box + 1;
      if (queries.col(i).allFinite()) {
        const std::int64_t x = cellIndex(queries(0, i), radius_) - lo_.x, y = cellIndex(queries(1, i), radius_) - lo_.y,
                           z = cellIndex(queries(2, i), radius_) - lo_.z;
        const bool inside = x >= 0 && y >= 0 && z >= 0 && x < size_.x && y < size_.y && z < size_.z;
        k = inside ? static_cast<std::size_t>((z * size_.y + y) * size_.x + x) : box;
      }
      key[static_cast<std::size_t>(i)] = k;
      ++start[k + 1];
    }
    std::partial_sum(start.begin(), start.end(), start.begin());
    std::vector<int> order(key.size());
    for (std::size_t i = 0; i < key.size(); ++i)
      order[start[key[i]]++] = static_cast<int>(i);
    return order;
  }
  struct Key {
    Cell cell;
    bool finite;
    int index;
  };
  std::vector<Key> keys(static_cast<std::size_t>(queries.cols()));
  for (Eigen::Index i = 0; i < queries.cols(); ++i) {
    Key& k = keys[static_cast<std::size_t>(i)];
    k.index = static_cast<int>(i);
    k.finite = queries.col(i).allFinite();
    if (k.finite)
      k.cell = {cellIndex(queries(0, i), radius_), cellIndex(queries(1, i), radius_),
                cellIndex(queries(2, i), radius_)};
  }
  std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
    if (a.finite != b.finite)
      return a.finite;
    if (a.cell.x != b.cell.x)
      return a.cell.x < b.cell.x;
    if (a.cell.y != b.cell.y)
      return a.cell.y < b.cell.y;
    if (a.cell.z != b.cell.z)
      return a.cell.z < b.cell.z;
    return a.index < b.index;
  });
  std::vector<int> order(keys.size());
  for (std::size_t k = 0; k < keys.size(); ++k)
    order[k] = keys[k].index;
  return order;
}

} // namespace core
} // namespace pcl_dgr
