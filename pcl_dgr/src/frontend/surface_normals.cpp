#include <pcl_dgr/frontend/surface_normals.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <limits>

namespace pcl_dgr {
namespace frontend {

std::vector<Eigen::Vector3f> estimateNormals(const std::vector<Eigen::Vector3f>& points,
                                             const RadiusNeighbourhoods& neighbourhoods)
{
  const std::size_t n = points.size();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Eigen::Vector3f> normals(n, Eigen::Vector3f::Constant(nan));
#pragma omp parallel for schedule(static)
  for (std::int64_t s = 0; s < static_cast<std::int64_t>(n); ++s) {
    const std::size_t i = static_cast<std::size_t>(s);
    const int k = neighbourhoods.innerSize(i);
    if (k < 3)
      continue;
    const int* nb = neighbourhoods.indices(i);
    // Centred on the query point first, so that far-from-origin clouds keep their precision.
    const Eigen::Vector3d origin = points[i].cast<double>();
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int j = 0; j < k; ++j)
      mean += points[static_cast<std::size_t>(nb[j])].cast<double>() - origin;
    mean /= k;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int j = 0; j < k; ++j) {
      const Eigen::Vector3d d = points[static_cast<std::size_t>(nb[j])].cast<double>() - origin - mean;
      cov.noalias() += d * d.transpose();
    }
    cov /= k;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(cov);
    Eigen::Vector3d normal = eig.eigenvectors().col(0);
    if (!normal.allFinite() || !(normal.squaredNorm() > 0.0))
      continue;
    normal.normalize();
    Eigen::Index largest = 0;
    normal.cwiseAbs().maxCoeff(&largest);
    if (normal[largest] < 0.0)
      normal = -normal;
    normals[i] = normal.cast<float>();
  }
  return normals;
}

void orientTowardViewpoint(const std::vector<Eigen::Vector3f>& points, std::vector<Eigen::Vector3f>& normals,
                           const Eigen::Vector3f& viewpoint)
{
  for (std::size_t i = 0; i < points.size(); ++i)
    if (normals[i].dot(viewpoint - points[i]) < 0.0f)
      normals[i] = -normals[i];
}

} // namespace frontend
} // namespace pcl_dgr
