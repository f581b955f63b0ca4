#include <pcl_dgr/sparse/coordinate_manager.h>

#include <algorithm>
#include <chrono>
#include <string>

namespace pcl_dgr {
namespace sparse {

namespace {
struct Stopwatch {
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

CoordinateManager::CoordinateManager(int dimension)
    : dimension_(dimension), subspace_dims_(dimension < 3 ? dimension : 3)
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

void CoordinateManager::prepareKernelMaps(const std::vector<KernelMapRequest>& requests)
{
  // Coordinate sets, finest first: each strided set is floored from the request's input set.
  std::vector<KernelMapRequest> strided;
  for (const KernelMapRequest& r : requests)
    if (r.out_stride > r.in_stride)
      strided.push_back(r);
  std::sort(strided.begin(), strided.end(),
            [](const KernelMapRequest& a, const KernelMapRequest& b) { return a.out_stride < b.out_stride; });
  for (const KernelMapRequest& r : strided)
    if (hasStride(r.in_stride))
      stridedCoordinates(r.in_stride, r.out_stride);

  // What is missing: maps whose sets exist (the layers report the others when they run), and
  // their indexes. Deduplicated, largest input first so that the longest builds start first.
  std::vector<KernelMapRequest> todo;
  for (const KernelMapRequest& r : requests) {
    if (!hasStride(r.in_stride) || !hasStride(r.out_stride))
      continue;
    auto same = [&](const KernelMapRequest& o) {
      return o.in_stride == r.in_stride && o.out_stride == r.out_stride && o.kernel_size == r.kernel_size;
    };
    auto it = std::find_if(todo.begin(), todo.end(), same);
    if (it != todo.end()) {
      it->by_input = it->by_input || r.by_input;
      continue;
    }
    if (maps_.count(std::make_tuple(r.in_stride, r.out_stride, r.kernel_size)) == 0)
      todo.push_back(r);
  }
  if (todo.empty())
    return;
  std::stable_sort(todo.begin(), todo.end(), [&](const KernelMapRequest& a, const KernelMapRequest& b) {
    return coordinates(a.in_stride).size() > coordinates(b.in_stride).size();
  });
  std::vector<int> index_strides;
  for (const KernelMapRequest& r : todo)
    for (int s : {r.in_stride, r.out_stride})
      if (indexes_.count(s) == 0 && std::find(index_strides.begin(), index_strides.end(), s) == index_strides.end())
        index_strides.push_back(s);

  Stopwatch sw(map_seconds_);
  std::vector<std::unique_ptr<SubspaceIndex>> new_indexes(index_strides.size());
  const int64_t n_indexes = static_cast<int64_t>(index_strides.size());
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1)
#endif
  for (int64_t i = 0; i < n_indexes; ++i)
    new_indexes[static_cast<size_t>(i)] =
        std::make_unique<SubspaceIndex>(coordinates(index_strides[static_cast<size_t>(i)]), subspace_dims_);
  for (size_t i = 0; i < index_strides.size(); ++i)
    indexes_[index_strides[i]] = std::move(new_indexes[i]);

  // Nested parallel regions inside KernelMap::build run on their own thread only.
  std::vector<std::unique_ptr<KernelMap>> new_maps(todo.size());
  const int64_t n_maps = static_cast<int64_t>(todo.size());
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 1)
#endif
  for (int64_t i = 0; i < n_maps; ++i) {
    const KernelMapRequest& r = todo[static_cast<size_t>(i)];
    auto map = KernelMap::build(coordinates(r.in_stride), *indexes_.at(r.in_stride), coordinates(r.out_stride),
                                *indexes_.at(r.out_stride), r.kernel_size, r.in_stride);
    if (r.by_input)
      map->byInput();
    new_maps[static_cast<size_t>(i)] = std::move(map);
  }
  for (size_t i = 0; i < todo.size(); ++i)
    maps_[std::make_tuple(todo[i].in_stride, todo[i].out_stride, todo[i].kernel_size)] = std::move(new_maps[i]);
}

} // namespace sparse
} // namespace pcl_dgr
