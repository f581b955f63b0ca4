#include <pcl_dgr/frontend/fcgf_features.h>

#include <cmath>
#include <stdexcept>

#ifdef PCL_DGR_HAVE_EMBEDDED_FCGF_MODEL
extern "C" const unsigned char pcl_dgr_embedded_fcgf_model_begin[];
extern "C" const unsigned char pcl_dgr_embedded_fcgf_model_end[];
#endif

namespace pcl_dgr {
namespace frontend {

VoxelTensor buildVoxelTensor(const std::vector<Eigen::Vector3f>& points, double voxel_size)
{
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size))
    throw std::invalid_argument("voxel size must be a positive number");
  std::vector<std::int32_t> coords(3 * points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    for (int d = 0; d < 3; ++d) {
      const double c = std::floor(static_cast<double>(points[i][d]) / voxel_size);
      if (!std::isfinite(c) || std::abs(c) > sparse::kMaxAbsCoordinate)
        throw std::invalid_argument("a point is not finite or too far from the origin for the voxel grid");
      coords[3 * i + static_cast<std::size_t>(d)] = static_cast<std::int32_t>(c);
    }
  VoxelTensor out;
  out.tensor = sparse::onesOnDistinctRows(3, coords, out.row_of);
  return out;
}

namespace {
const sparse::ModelKind& fcgfKind()
{
  static const sparse::ModelKind kind{"FCGF descriptor network", 3, 1, 0, true, "ones"};
  return kind;
}
} // namespace

FcgfNetwork::FcgfNetwork(sparse::ModelFile model) : model_(std::move(model)) { fcgfKind().check(model_.metadata()); }

FcgfNetwork::Ptr FcgfNetwork::load(const std::string& path)
{
  return std::make_shared<const FcgfNetwork>(sparse::ModelFile::load(path, fcgfKind().loadOptions()));
}

FcgfNetwork::Ptr FcgfNetwork::fromMemory(const void* data, std::size_t size, bool static_buffer)
{
  return std::make_shared<const FcgfNetwork>(
      sparse::ModelFile::loadFromMemory(data, size, fcgfKind().loadOptions(static_buffer)));
}

FcgfNetwork::Ptr FcgfNetwork::embedded()
{
#ifdef PCL_DGR_HAVE_EMBEDDED_FCGF_MODEL
  // Loaded once: the weights stay in the library's read-only data.
  static const Ptr network =
      fromMemory(pcl_dgr_embedded_fcgf_model_begin,
                 static_cast<std::size_t>(pcl_dgr_embedded_fcgf_model_end - pcl_dgr_embedded_fcgf_model_begin), true);
  return network;
#else
  return nullptr;
#endif
}

FeatureMatrix FcgfNetwork::describe(const VoxelTensor& voxels) const
{
  if (voxels.tensor.isNull() || voxels.tensor.size() == 0)
    return FeatureMatrix(0, dimensions());
  return model_.network()->infer(voxels.tensor).features();
}

FeatureMatrix FcgfNetwork::describe(const std::vector<Eigen::Vector3f>& points, double voxel_size) const
{
  FeatureMatrix out(static_cast<Eigen::Index>(points.size()), dimensions());
  if (points.empty())
    return out;
  const VoxelTensor in = buildVoxelTensor(points, voxel_size);
  const FeatureMatrix f = describe(in);
  for (std::size_t i = 0; i < points.size(); ++i)
    out.row(static_cast<Eigen::Index>(i)) = f.row(in.row_of[i]);
  return out;
}

} // namespace frontend
} // namespace pcl_dgr
