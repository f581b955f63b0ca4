#include <pcl_dgr/sparse/coordinate_set.h>

#include <cstring>
#include <string>

namespace pcl_dgr {
namespace sparse {

namespace {
uint64_t tableCapacity(int64_t n)
{
  uint64_t cap = 16;
  while (cap < static_cast<uint64_t>(n) * 2)
    cap <<= 1;
  return cap;
}
} // namespace

std::shared_ptr<const CoordinateSet> CoordinateSet::build(int dimension, int tensor_stride, const int32_t* coords,
                                                          int64_t n, std::vector<int32_t>* inverse)
{
  if (dimension < 1 || dimension > kMaxDimension)
    throw std::invalid_argument("CoordinateSet: dimension must be in 1.." + std::to_string(kMaxDimension) + ", got " +
                                std::to_string(dimension));
  if (tensor_stride < 1)
    throw std::invalid_argument("CoordinateSet: tensor stride must be >= 1");
  if (n < 0 || n > (int64_t(1) << 30))
    throw std::invalid_argument("CoordinateSet: number of points out of range");
  if (n > 0 && coords == nullptr)
    throw std::invalid_argument("CoordinateSet: null coordinates");
  std::shared_ptr<CoordinateSet> set(new CoordinateSet(dimension, tensor_stride));
  const int D = dimension;
  for (int64_t i = 0; i < n * D; ++i) {
    if (coords[i] > kMaxAbsCoordinate || coords[i] < -kMaxAbsCoordinate)
      throw std::invalid_argument("CoordinateSet: coordinate " + std::to_string(coords[i]) + " at row " +
                                  std::to_string(i / D) + " exceeds +-" + std::to_string(kMaxAbsCoordinate));
  }
  const uint64_t cap = tableCapacity(n);
  set->slots_.assign(cap, 0);
  set->mask_ = cap - 1;
  set->coords_.reserve(static_cast<size_t>(n * D));
  if (inverse)
    inverse->resize(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    const int32_t* c = coords + i * D;
    const uint64_t h = hashCoordinates(c, D);
    const uint64_t tag = h >> 32;
    uint64_t pos = h & set->mask_;
    int64_t found = -1;
    while (true) {
      const uint64_t slot = set->slots_[pos];
      if (slot == 0)
        break;
      if ((slot >> 32) == tag) {
        const int64_t row = static_cast<int64_t>(slot & 0xFFFFFFFFull) - 1;
        if (equalCoordinates(set->coords_.data() + row * D, c, D)) {
          found = row;
          break;
        }
      }
      pos = (pos + 1) & set->mask_;
    }
    if (found < 0) {
      found = set->size_++;
      set->coords_.insert(set->coords_.end(), c, c + D);
      set->slots_[pos] = (tag << 32) | static_cast<uint64_t>(found + 1);
    }
    if (inverse)
      (*inverse)[static_cast<size_t>(i)] = static_cast<int32_t>(found);
  }
  return set;
}

int64_t CoordinateSet::find(const int32_t* c) const
{
  const int D = dimension_;
  const uint64_t h = hashCoordinates(c, D);
  const uint64_t tag = h >> 32;
  uint64_t pos = h & mask_;
  while (true) {
    const uint64_t slot = slots_[pos];
    if (slot == 0)
      return -1;
    if ((slot >> 32) == tag) {
      const int64_t row = static_cast<int64_t>(slot & 0xFFFFFFFFull) - 1;
      if (equalCoordinates(coords_.data() + row * D, c, D))
        return row;
    }
    pos = (pos + 1) & mask_;
  }
}

} // namespace sparse
} // namespace pcl_dgr
