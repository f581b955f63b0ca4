#include <pcl_dgr/frontend/dominant_plane.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>

#include <algorithm>
#include <stdexcept>

namespace pcl_dgr {
namespace frontend {

PlaneFit fitDominantPlane(const std::vector<Eigen::Vector3f>& points, double distance)
{
  if (!(distance > 0.0))
    throw std::invalid_argument("fitDominantPlane: the distance must be positive");
  PlaneFit fit;
  fit.on_plane.assign(points.size(), 0);
  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::Indices rows; // cloud point -> input index
  cloud->reserve(points.size());
  rows.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    if (points[i].allFinite()) {
      cloud->push_back(pcl::PointXYZ(points[i].x(), points[i].y(), points[i].z()));
      rows.push_back(static_cast<pcl::index_t>(i));
    }
  if (cloud->size() < 3)
    return fit;
  auto model = pcl::make_shared<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>(cloud);
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, distance); // seeded with PCL's constant
  ransac.setMaxIterations(1000);
  ransac.setProbability(0.999);
  if (!ransac.computeModel())
    return fit;
  Eigen::VectorXf coefficients;
  ransac.getModelCoefficients(coefficients);
  // The fit on all inliers, not on the 3 points that found them: the tilt of a 3-point plane
  // shaves the far ground off its inliers.
  pcl::Indices inliers;
  ransac.getInliers(inliers);
  Eigen::VectorXf refined;
  model->optimizeModelCoefficients(inliers, coefficients, refined);
  if (refined.size() == 4 && refined.allFinite())
    coefficients = refined;
  model->selectWithinDistance(coefficients, distance, inliers);
  fit.coefficients = coefficients.head<4>();
  for (const pcl::index_t k : inliers)
    fit.on_plane[static_cast<std::size_t>(rows[static_cast<std::size_t>(k)])] = 1;
  fit.inliers = inliers.size();
  return fit;
}

std::size_t excludeDominantPlane(const std::vector<Eigen::Vector3f>& points, double distance, std::vector<char>& valid,
                                 double min_kept_fraction)
{
  if (valid.size() != points.size())
    throw std::invalid_argument("excludeDominantPlane: one validity flag per point is needed");
  const PlaneFit fit = fitDominantPlane(points, distance);
  std::size_t valid_before = 0, cleared = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (valid[i]) {
      ++valid_before;
      cleared += fit.on_plane[i] ? 1 : 0;
    }
  const std::size_t kept = valid_before - cleared;
  if (cleared == 0 || kept < 3 || static_cast<double>(kept) < min_kept_fraction * static_cast<double>(valid_before))
    return 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (fit.on_plane[i])
      valid[i] = 0;
  return cleared;
}

} // namespace frontend
} // namespace pcl_dgr
