#include <pcl_dgr/frontend/radius_neighbourhoods.h>

#include <algorithm>
#include <limits>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace pcl_dgr {
namespace frontend {

namespace {

struct Cell {
  std::int64_t x = 0, y = 0, z = 0;
  bool operator==(const Cell& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator<(const Cell& o) const { return x != o.x ? x < o.x : (y != o.y ? y < o.y : z < o.z); }
};

std::uint64_t hashCell(const Cell& c)
{
  std::uint64_t h = static_cast<std::uint64_t>(c.x) * 0x9E3779B97F4A7C15ull;
  h ^= static_cast<std::uint64_t>(c.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
  h ^= static_cast<std::uint64_t>(c.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
  return h ^ (h >> 31);
}

// Occupied cells in an open-addressing table; each holds a range of the cell-sorted point order.
class CellTable {
public:
  struct Slot {
    Cell cell;
    std::uint32_t begin = 0, end = 0; // begin == end: empty
  };

  explicit CellTable(std::size_t cells)
  {
    std::size_t size = 16;
    while (size < 2 * cells)
      size *= 2;
    slots_.resize(size);
    mask_ = size - 1;
  }
  void insert(const Cell& c, std::uint32_t begin, std::uint32_t end)
  {
    for (std::uint64_t s = hashCell(c) & mask_;; s = (s + 1) & mask_)
      if (slots_[s].begin == slots_[s].end) {
        slots_[s] = {c, begin, end};
        return;
      }
  }
  const Slot* find(const Cell& c) const
  {
    for (std::uint64_t s = hashCell(c) & mask_;; s = (s + 1) & mask_) {
      const Slot& slot = slots_[s];
      if (slot.begin == slot.end)
        return nullptr;
      if (slot.cell == c)
        return &slot;
    }
  }

private:
  std::vector<Slot> slots_;
  std::uint64_t mask_ = 0;
};

} // namespace

RadiusNeighbourhoods::RadiusNeighbourhoods(const std::vector<Eigen::Vector3f>& points, float radius, float inner_radius)
{
  if (!(radius > 0.0f) || !std::isfinite(radius) || !(inner_radius > 0.0f) || inner_radius > radius)
    throw std::invalid_argument("RadiusNeighbourhoods: radii must satisfy 0 < inner_radius <= radius");
  const std::size_t n = points.size();
  if (n >= static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::invalid_argument("RadiusNeighbourhoods: too many points");
  begin_.assign(n + 1, 0);
  inner_.assign(n, 0);
  if (n == 0)
    return;

  // Cell of every finite point; cells are `radius` wide, so all neighbours lie in the 27 around.
  const double inv = 1.0 / static_cast<double>(radius);
  constexpr double kLimit = 1099511627776.0; // 2^40 cells either way
  std::vector<Cell> cell(n);
  std::vector<char> finite(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = points[i];
    if (!p.allFinite())
      continue;
    const double cx = std::floor(p.x() * inv), cy = std::floor(p.y() * inv), cz = std::floor(p.z() * inv);
    if (std::abs(cx) > kLimit || std::abs(cy) > kLimit || std::abs(cz) > kLimit)
      throw std::invalid_argument("RadiusNeighbourhoods: coordinates too large for the neighbourhood radius");
    cell[i] = {static_cast<std::int64_t>(cx), static_cast<std::int64_t>(cy), static_cast<std::int64_t>(cz)};
    finite[i] = 1;
  }
  std::vector<std::uint32_t> order;
  order.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    if (finite[i])
      order.push_back(static_cast<std::uint32_t>(i));
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return cell[a] < cell[b]; });
  std::size_t cells = 0;
  for (std::size_t k = 0; k < order.size(); ++k)
    cells += (k == 0 || !(cell[order[k]] == cell[order[k - 1]])) ? 1 : 0;
  CellTable table(cells);
  std::vector<Eigen::Vector3f> sorted(order.size());
  for (std::size_t k = 0; k < order.size();) {
    std::size_t e = k;
    while (e < order.size() && cell[order[e]] == cell[order[k]])
      ++e;
    table.insert(cell[order[k]], static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(e));
    k = e;
  }
  for (std::size_t k = 0; k < order.size(); ++k)
    sorted[k] = points[order[k]];

  // Queries go cell by cell: the points of one cell share the 27 cells around it, so those are
  // gathered once into flat arrays and every query scans them in SIMD lanes, with branch-free
  // compaction (the scan order is the same as one hash lookup per query and cell would give).
  std::vector<std::uint32_t> cell_first;
  cell_first.reserve(cells + 1);
  for (std::size_t k = 0; k < order.size(); ++k)
    if (k == 0 || !(cell[order[k]] == cell[order[k - 1]]))
      cell_first.push_back(static_cast<std::uint32_t>(k));
  cell_first.push_back(static_cast<std::uint32_t>(order.size()));

  const float r2 = radius * radius, inner2 = inner_radius * inner_radius;
  std::vector<std::vector<int>> cell_index(cells);
  std::vector<std::vector<float>> cell_distance(cells);
  std::vector<std::uint32_t> local_begin(order.size(), 0); // where a query's list starts in its cell's output
  std::vector<std::uint64_t> count(n, 0);
#pragma omp parallel
  {
    std::vector<float> cx, cy, cz, d2, sd;
    std::vector<int> ci, si;
#pragma omp for schedule(dynamic, 4)
    for (std::int64_t c = 0; c < static_cast<std::int64_t>(cells); ++c) {
      const std::uint32_t q_begin = cell_first[static_cast<std::size_t>(c)];
      const std::uint32_t q_end = cell_first[static_cast<std::size_t>(c) + 1];
      const Cell home = cell[order[q_begin]];
      cx.clear();
      cy.clear();
      cz.clear();
      ci.clear();
      for (std::int64_t dx = -1; dx <= 1; ++dx)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
          for (std::int64_t dz = -1; dz <= 1; ++dz) {
            const CellTable::Slot* s = table.find({home.x + dx, home.y + dy, home.z + dz});
            if (!s)
              continue;
            for (std::uint32_t k = s->begin; k < s->end; ++k) {
              cx.push_back(sorted[k].x());
              cy.push_back(sorted[k].y());
              cz.push_back(sorted[k].z());
              ci.push_back(static_cast<int>(order[k]));
            }
          }
      const std::size_t m_count = ci.size();
      d2.resize(m_count);
      auto& out_index = cell_index[static_cast<std::size_t>(c)];
      auto& out_distance = cell_distance[static_cast<std::size_t>(c)];
      for (std::uint32_t q = q_begin; q < q_end; ++q) {
        const float px = sorted[q].x(), py = sorted[q].y(), pz = sorted[q].z();
        const float* __restrict x = cx.data();
        const float* __restrict y = cy.data();
        const float* __restrict z = cz.data();
        float* __restrict d = d2.data();
        for (std::size_t m = 0; m < m_count; ++m) {
          const float ex = x[m] - px, ey = y[m] - py, ez = z[m] - pz;
          d[m] = ex * ex + ey * ey + ez * ez;
        }
        // Branch-free compaction writes one slot past the last kept entry, hence the scratch room.
        si.resize(2 * m_count + 1);
        sd.resize(2 * m_count + 1);
        std::size_t kept = 0;
        for (std::size_t m = 0; m < m_count; ++m) {
          si[kept] = ci[m];
          sd[kept] = d[m];
          kept += d[m] <= inner2 ? 1 : 0;
        }
        const std::size_t inner = kept;
        for (std::size_t m = 0; m < m_count; ++m) {
          si[kept] = ci[m];
          sd[kept] = d[m];
          kept += (d[m] > inner2) & (d[m] <= r2) ? 1 : 0;
        }
        const std::size_t start = out_index.size();
        out_index.insert(out_index.end(), si.begin(), si.begin() + static_cast<std::ptrdiff_t>(kept));
        out_distance.insert(out_distance.end(), sd.begin(), sd.begin() + static_cast<std::ptrdiff_t>(kept));
        const std::size_t i = order[q];
        inner_[i] = static_cast<int>(inner);
        count[i] = kept;
        local_begin[q] = static_cast<std::uint32_t>(start);
      }
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    begin_[i + 1] = begin_[i] + count[i];
  index_.resize(begin_[n]);
  squared_distance_.resize(begin_[n]);
#pragma omp parallel for schedule(dynamic, 4)
  for (std::int64_t c = 0; c < static_cast<std::int64_t>(cells); ++c) {
    const auto& src_index = cell_index[static_cast<std::size_t>(c)];
    const auto& src_distance = cell_distance[static_cast<std::size_t>(c)];
    for (std::uint32_t q = cell_first[static_cast<std::size_t>(c)]; q < cell_first[static_cast<std::size_t>(c) + 1]; ++q) {
      const std::size_t i = order[q];
      std::copy_n(src_index.begin() + local_begin[q], count[i], index_.begin() + static_cast<std::ptrdiff_t>(begin_[i]));
      std::copy_n(src_distance.begin() + local_begin[q], count[i],
                  squared_distance_.begin() + static_cast<std::ptrdiff_t>(begin_[i]));
    }
  }
}

} // namespace frontend
} // namespace pcl_dgr
