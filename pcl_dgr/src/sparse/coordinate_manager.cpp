#include <pcl_dgr/sparse/coordinate_manager.h>

#include <chrono>
#include <string>

namespace pcl_dgr {
namespace sparse {

namespace {
struct Stopwatch
{
  double& acc;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  explicit Stopwatch(double& a) : acc(a) {}
  ~Stopwatch() { acc += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
};

int32_t floorToStride(int32_t c, int32_t s)
{
  if ((s & (s - 1)) == 0)
    return c & ~(s - 1); // two's complement: rounds toward -inf, like ME's float floor
  int32_t q = c / s;
  if ((c % s != 0) && (c < 0))
    --q;
  return q * s;
}
} // namespace

CoordinateManager::CoordinateManager(int dimension) : dimension_(dimension), subspace_dims_(dimension < 3 ? dimension : 3)
{
  if (dimension < 1 || dimension > kMaxDimension)
    throw std::invalid_argument("CoordinateManager: dimension must be in 1.." + std::to_string(kMaxDimension));
}

void CoordinateManager::setInput(std::shared_ptr<const CoordinateSet> set)
{
  if (!set || set->dimension() != dimension_ || set->tensorStride() != 1)
    throw std::invalid_argument("CoordinateManager::setInput: need a stride-1 set of dimension " +
                                std::to_string(dimension_));
  if (hasStride(1))
    throw std::logic_error("CoordinateManager::setInput: the input set already exists");
  sets_[1] = std::move(set);
}

const CoordinateSet& CoordinateManager::coordinates(int tensor_stride) const
{
  auto it = sets_.find(tensor_stride);
  if (it == sets_.end())
    throw std::out_of_range("CoordinateManager: no coordinates at tensor stride " + std::to_string(tensor_stride));
  return *it->second;
}

const CoordinateSet& CoordinateManager::stridedCoordinates(int in_stride, int out_stride)
{
  auto it = sets_.find(out_stride);
  if (it != sets_.end())
    return *it->second;
  if (out_stride < in_stride || out_stride % in_stride != 0)
    throw std::invalid_argument("CoordinateManager: output stride " + std::to_string(out_stride) +
                                " is not a multiple of input stride " + std::to_string(in_stride));
  Stopwatch sw(map_seconds_);
  const CoordinateSet& in = coordinates(in_stride);
  const int D = dimension_;
  std::vector<int32_t> c(in.data().size());
  for (size_t i = 0; i < c.size(); ++i)
    c[i] = floorToStride(in.data()[i], out_stride);
  auto set = CoordinateSet::build(D, out_stride, c.data(), in.size());
  const CoordinateSet& ref = *set;
  sets_[out_stride] = std::move(set);
  return ref;
}

void CoordinateManager::setSubspaceDims(int m)
{
  if (m < 1 || m > dimension_)
    throw std::invalid_argument("CoordinateManager::setSubspaceDims: m must be in 1..D");
  subspace_dims_ = m;
  indexes_.clear();
  maps_.clear();
}

const SubspaceIndex& CoordinateManager::subspaceIndex(int tensor_stride)
{
  auto it = indexes_.find(tensor_stride);
  if (it != indexes_.end())
    return *it->second;
  Stopwatch sw(map_seconds_);
  auto idx = std::make_unique<SubspaceIndex>(coordinates(tensor_stride), subspace_dims_);
  const SubspaceIndex& ref = *idx;
  indexes_[tensor_stride] = std::move(idx);
  return ref;
}

const KernelMap& CoordinateManager::kernelMap(int in_stride, int out_stride, int kernel_size)
{
  const auto key = std::make_tuple(in_stride, out_stride, kernel_size);
  auto it = maps_.find(key);
  if (it != maps_.end())
    return *it->second;
  const CoordinateSet& in = coordinates(in_stride);
  const CoordinateSet& out = coordinates(out_stride);
  const SubspaceIndex& index = subspaceIndex(in_stride);
  const SubspaceIndex& out_index = subspaceIndex(out_stride);
  Stopwatch sw(map_seconds_);
  auto map = KernelMap::build(in, index, out, out_index, kernel_size, in_stride);
  const KernelMap& ref = *map;
  maps_[key] = std::move(map);
  return ref;
}

} // namespace sparse
} // namespace pcl_dgr
