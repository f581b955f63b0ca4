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
  out.tensor = sparse::onesOnDistinctRows(6, coords, out.row_of);
  return out;
}

namespace {
const sparse::ModelKind& inlierNetworkKind()
{
  static const sparse::ModelKind kind{"6D inlier network", 6, 1, 1, false, "ones"};
  return kind;
}
} // namespace

InlierNetwork::InlierNetwork(sparse::ModelFile model) : model_(std::move(model))
{
  inlierNetworkKind().check(model_.metadata());
}

InlierNetwork::Ptr InlierNetwork::load(const std::string& path)
{
  return std::make_shared<const InlierNetwork>(sparse::ModelFile::load(path, inlierNetworkKind().loadOptions()));
}

InlierNetwork::Ptr InlierNetwork::fromMemory(const void* data, std::size_t size, bool static_buffer)
{
  return std::make_shared<const InlierNetwork>(
      sparse::ModelFile::loadFromMemory(data, size, inlierNetworkKind().loadOptions(static_buffer)));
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
