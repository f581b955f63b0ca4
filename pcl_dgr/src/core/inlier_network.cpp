#include <pcl_dgr/core/inlier_network.h>

#include <cmath>
#include <stdexcept>

namespace pcl_dgr {
namespace core {

CorrespondenceTensor buildCorrespondenceTensor(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                               double voxel_size)
{
  if (source.cols() != target.cols())
    throw std::invalid_argument("source and target correspondence sets differ in size");
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size))
    throw std::invalid_argument("voxel size must be a positive number");
  const Eigen::Index n = source.cols();
  std::vector<std::int32_t> coords(static_cast<std::size_t>(6 * n));
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      const double s = std::floor(source(d, i) / voxel_size), t = std::floor(target(d, i) / voxel_size);
      if (!std::isfinite(s) || !std::isfinite(t) || std::abs(s) > sparse::kMaxAbsCoordinate ||
          std::abs(t) > sparse::kMaxAbsCoordinate)
        throw std::invalid_argument("a correspondence is not finite or too far from the origin for the 6D grid");
      coords[static_cast<std::size_t>(6 * i + d)] = static_cast<std::int32_t>(s);
      coords[static_cast<std::size_t>(6 * i + 3 + d)] = static_cast<std::int32_t>(t);
    }
  }
  CorrespondenceTensor out;
  sparse::Deduplication dedup = sparse::deduplicateCoordinates(6, coords);
  out.row_of = std::move(dedup.unique_index);
  out.tensor = sparse::SparseTensor::withOnes(6, dedup.coordinates, 1);
  return out;
}

InlierNetwork::InlierNetwork(sparse::ModelFile model) : model_(std::move(model))
{
  const sparse::ModelMetadata& m = model_.metadata();
  const sparse::ResUNetConfig& a = m.architecture;
  if (a.dimension != 6 || a.in_channels != 1 || a.out_channels != 1)
    throw sparse::ModelFileError("not a 6D inlier network: architecture has D=" + std::to_string(a.dimension) + ", " +
                                 std::to_string(a.in_channels) + " input and " + std::to_string(a.out_channels) +
                                 " output channels (expected 6, 1, 1)");
  if (m.input_feature_type != "ones")
    throw sparse::ModelFileError("unsupported input feature type '" + m.input_feature_type + "' (expected 'ones')");
}

InlierNetwork::Ptr InlierNetwork::load(const std::string& path)
{
  sparse::LoadOptions o;
  o.expected_dimension = 6;
  return std::make_shared<const InlierNetwork>(sparse::ModelFile::load(path, o));
}

InlierNetwork::Ptr InlierNetwork::fromMemory(const void* data, std::size_t size, bool static_buffer)
{
  sparse::LoadOptions o;
  o.expected_dimension = 6;
  o.buffer_outlives_network = static_buffer;
  return std::make_shared<const InlierNetwork>(sparse::ModelFile::loadFromMemory(data, size, o));
}

std::vector<float> InlierNetwork::logits(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                         double voxel_size) const
{
  std::vector<float> out(static_cast<std::size_t>(source.cols()));
  if (out.empty())
    return out;
  const CorrespondenceTensor in = buildCorrespondenceTensor(source, target, voxel_size);
  const sparse::SparseTensor y = model_.network()->infer(in.tensor);
  const sparse::FeatureMatrix& f = y.features();
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = f(in.row_of[i], 0);
  return out;
}

std::vector<float> InlierNetwork::probabilities(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                                double voxel_size) const
{
  std::vector<float> p = logits(source, target, voxel_size);
  for (float& v : p)
    v = sigmoid(v);
  return p;
}

} // namespace core
} // namespace pcl_dgr
