#include <pcl_dgr/sparse/sparse_tensor.h>

#include <string>

namespace pcl_dgr {
namespace sparse {

SparseTensor::SparseTensor(std::shared_ptr<CoordinateManager> manager, int tensor_stride, FeatureMatrix features)
    : manager_(std::move(manager)), stride_(tensor_stride)
{
  if (!manager_)
    throw std::invalid_argument("SparseTensor: null coordinate manager");
  const CoordinateSet& set = manager_->coordinates(tensor_stride);
  if (features.rows() != set.size())
    throw std::invalid_argument("SparseTensor: " + std::to_string(features.rows()) + " feature rows for " +
                                std::to_string(set.size()) + " coordinates");
  features_ = std::make_shared<const FeatureMatrix>(std::move(features));
}

SparseTensor SparseTensor::fromCoordinates(int dimension, const std::vector<int32_t>& coords, FeatureMatrix features)
{
  if (dimension < 1 || dimension > kMaxDimension)
    throw std::invalid_argument("SparseTensor: dimension must be in 1.." + std::to_string(kMaxDimension) + ", got " +
                                std::to_string(dimension));
  if (coords.size() % static_cast<size_t>(dimension) != 0)
    throw std::invalid_argument("SparseTensor: coordinate array size " + std::to_string(coords.size()) +
                                " is not a multiple of D = " + std::to_string(dimension));
  const int64_t n = static_cast<int64_t>(coords.size()) / dimension;
  if (features.rows() != n)
    throw std::invalid_argument("SparseTensor: " + std::to_string(features.rows()) + " feature rows for " +
                                std::to_string(n) + " coordinates");
  std::vector<int32_t> inverse;
  auto set = CoordinateSet::build(dimension, 1, coords.data(), n, &inverse);
  if (set->size() != n) {
    for (int64_t i = 0; i < n; ++i)
      if (inverse[static_cast<size_t>(i)] != i) {
        throw std::invalid_argument("SparseTensor: duplicate coordinate at row " + std::to_string(i) +
                                    " (same as row " + std::to_string(inverse[static_cast<size_t>(i)]) +
                                    "); call deduplicateCoordinates() first");
      }
  }
  auto manager = std::make_shared<CoordinateManager>(dimension);
  manager->setInput(std::move(set));
  return SparseTensor(std::move(manager), 1, std::move(features));
}

SparseTensor SparseTensor::fromCoordinates(const CoordinateMatrix& coords, FeatureMatrix features)
{
  std::vector<int32_t> flat(coords.data(), coords.data() + coords.size());
  return fromCoordinates(static_cast<int>(coords.cols()), flat, std::move(features));
}

SparseTensor SparseTensor::withOnes(int dimension, const std::vector<int32_t>& coords, int channels)
{
  if (dimension < 1 || channels < 1)
    throw std::invalid_argument("SparseTensor::withOnes: bad dimension or channel count");
  const int64_t n = static_cast<int64_t>(coords.size()) / dimension;
  return fromCoordinates(dimension, coords, FeatureMatrix::Ones(n, channels));
}

const FeatureMatrix& SparseTensor::features() const
{
  if (!features_)
    throw std::logic_error("SparseTensor: features of a null tensor");
  return *features_;
}

SparseTensor SparseTensor::withFeatures(FeatureMatrix features) const
{
  if (!manager_)
    throw std::logic_error("SparseTensor::withFeatures on a null tensor");
  return SparseTensor(manager_, stride_, std::move(features));
}

Deduplication deduplicateCoordinates(int dimension, const std::vector<int32_t>& coords)
{
  if (dimension < 1 || dimension > kMaxDimension || coords.size() % static_cast<size_t>(dimension) != 0)
    throw std::invalid_argument("deduplicateCoordinates: bad dimension or array size");
  const int64_t n = static_cast<int64_t>(coords.size()) / dimension;
  std::vector<int32_t> inverse;
  auto set = CoordinateSet::build(dimension, 1, coords.data(), n, &inverse);
  Deduplication out;
  out.coordinates = set->data();
  out.unique_index.assign(inverse.begin(), inverse.end());
  out.first_row.assign(static_cast<size_t>(set->size()), -1);
  for (int64_t i = 0; i < n; ++i) {
    int64_t& f = out.first_row[static_cast<size_t>(inverse[static_cast<size_t>(i)])];
    if (f < 0)
      f = i;
  }
  return out;
}

SparseTensor onesOnDistinctRows(int dimension, const std::vector<int32_t>& coords, std::vector<int64_t>& row_of)
{
  Deduplication dedup = deduplicateCoordinates(dimension, coords);
  row_of = std::move(dedup.unique_index);
  return SparseTensor::withOnes(dimension, dedup.coordinates, 1);
}

} // namespace sparse
} // namespace pcl_dgr
