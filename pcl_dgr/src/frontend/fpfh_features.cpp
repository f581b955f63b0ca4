#include <pcl_dgr/frontend/fpfh_features.h>

#include <pcl_dgr/frontend/surface_normals.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace pcl_dgr {
namespace frontend {

const char* toString(NormalOrientation orientation)
{
  switch (orientation) {
  case NormalOrientation::Neighbourhood: return "neighbourhood";
  case NormalOrientation::SensorOrigin: return "sensor_origin";
  }
  return "unknown";
}

void fpfhPairFeatures(const Eigen::Vector3f& p1, Eigen::Vector3f n1, const Eigen::Vector3f& p2, Eigen::Vector3f n2,
                      bool coplanar_rule, float& f1, float& f2, float& f3)
{
  Eigen::Vector3f d = p2 - p1;
  const float length = d.norm();
  if (length == 0.0f) {
    f1 = f2 = f3 = 0.0f;
    return;
  }
  const float angle1 = n1.dot(d) / length;
  float angle2 = n2.dot(d) / length;
  // On a plane both tangent planes contain the line and n1 . n2 = +-1 decides theta (0 or pi);
  // a per-point sign vote is weakest there, so such a pair takes its relative sign from geometry.
  if (coplanar_rule && std::fabs(angle1) < kCoplanarCosine && std::fabs(angle2) < kCoplanarCosine &&
      n1.dot(n2) < 0.0f) {
    n2 = -n2;
    angle2 = -angle2;
  }
  // PCL takes as source the point whose normal makes the smaller angle with the line, comparing
  // acos(|a|); acos is decreasing, so comparing |a| is the same test without the acos.
  if (std::fabs(angle1) < std::fabs(angle2)) {
    std::swap(n1, n2);
    d = -d;
    f3 = -angle2;
  } else {
    f3 = angle1;
  }
  Eigen::Vector3f v = d.cross(n1);
  const float v_norm = v.norm();
  if (v_norm == 0.0f) {
    f1 = f2 = f3 = 0.0f;
    return;
  }
  v /= v_norm;
  const Eigen::Vector3f w = n1.cross(v);
  f2 = v.dot(n2);
  f1 = std::atan2(w.dot(n2), n1.dot(n2));
}

void orientTowardNeighbourhood(const std::vector<Eigen::Vector3f>& points, std::vector<Eigen::Vector3f>& normals,
                               const RadiusNeighbourhoods& neighbourhoods)
{
  const std::size_t n = points.size();
  // Measured on the redkitchen pairs and 40 synthetic pairs (matching inlier ratio): 0 (vote
  // alone) 0.108 / 0.0245, 0.1 0.112 / 0.0251, 0.3 0.113 / 0.0239.
  constexpr double tau = 0.1;
  // The vote of each point: how decidedly its neighbours lie on one side of its tangent plane.
  std::vector<double> clarity(n, 0.0);
#pragma omp parallel for schedule(static)
  for (std::int64_t s = 0; s < static_cast<std::int64_t>(n); ++s) {
    const std::size_t i = static_cast<std::size_t>(s);
    if (!normals[i].allFinite())
      continue;
    const Eigen::Vector3d normal = normals[i].cast<double>();
    const int* nb = neighbourhoods.indices(i);
    double vote = 0.0, magnitude = 0.0;
    for (int m = 0; m < neighbourhoods.size(i); ++m) {
      const double h = normal.dot((points[static_cast<std::size_t>(nb[m])] - points[i]).cast<double>());
      vote += h;
      magnitude += std::abs(h);
    }
    if (vote < 0.0)
      normals[i] = -normals[i];
    clarity[i] = magnitude > 0.0 ? std::abs(vote) / magnitude : 0.0;
  }
  // Where the vote is close to a tie (a plane, where float noise could decide it), agree with the
  // neighbours whose vote was clear instead.
  std::vector<Eigen::Vector3f> decided = normals;
#pragma omp parallel for schedule(static)
  for (std::int64_t s = 0; s < static_cast<std::int64_t>(n); ++s) {
    const std::size_t i = static_cast<std::size_t>(s);
    if (clarity[i] >= tau || !normals[i].allFinite())
      continue;
    const int* nb = neighbourhoods.indices(i);
    double agreement = 0.0;
    for (int m = 0; m < neighbourhoods.size(i); ++m) {
      const std::size_t j = static_cast<std::size_t>(nb[m]);
      if (j != i && clarity[j] >= tau)
        agreement += clarity[j] * static_cast<double>(normals[i].dot(normals[j]));
    }
    if (agreement < 0.0)
      decided[i] = -normals[i];
  }
  normals = std::move(decided);
}

namespace {

constexpr int kBins = 11;
constexpr int kDims = 3 * kBins;

inline int binOf(float scaled)
{
  const int b = static_cast<int>(std::floor(scaled));
  return b < 0 ? 0 : (b >= kBins ? kBins - 1 : b);
}

class ThreadCount {
public:
  explicit ThreadCount(unsigned threads)
  {
#ifdef _OPENMP
    saved_ = omp_get_max_threads();
    if (threads > 0)
      omp_set_num_threads(static_cast<int>(threads));
#else
    (void)threads;
#endif
  }
  ~ThreadCount()
  {
#ifdef _OPENMP
    omp_set_num_threads(saved_);
#endif
  }
  ThreadCount(const ThreadCount&) = delete;
  ThreadCount& operator=(const ThreadCount&) = delete;

private:
  int saved_ = 1;
};

} // namespace

FeatureMatrix fpfhDescriptors(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                              const RadiusNeighbourhoods& neighbourhoods, bool coplanar_rule, std::vector<char>* valid)
{
  const std::size_t n = points.size();
  if (normals.size() != n || neighbourhoods.numPoints() != n)
    throw std::invalid_argument("fpfhDescriptors: points, normals and neighbourhoods differ in size");
  const float theta_scale = static_cast<float>(kBins / (2.0 * M_PI));
  const float pi = static_cast<float>(M_PI);

  // SPFH of every point with a normal (a point without one contributes nothing).
  FeatureMatrix spfh = FeatureMatrix::Zero(static_cast<Eigen::Index>(n), kDims);
#pragma omp parallel for schedule(dynamic, 64)
  for (std::int64_t s = 0; s < static_cast<std::int64_t>(n); ++s) {
    const std::size_t i = static_cast<std::size_t>(s);
    const int k = neighbourhoods.size(i);
    if (k < 2 || !normals[i].allFinite())
      continue;
    const float increment = 100.0f / static_cast<float>(k - 1);
    const int* nb = neighbourhoods.indices(i);
    float* row = spfh.row(s).data();
    for (int m = 0; m < k; ++m) {
      const std::size_t j = static_cast<std::size_t>(nb[m]);
      if (j == i || !normals[j].allFinite())
        continue;
      float f1, f2, f3;
      fpfhPairFeatures(points[i], normals[i], points[j], normals[j], coplanar_rule, f1, f2, f3);
      row[binOf((f1 + pi) * theta_scale)] += increment;
      row[kBins + binOf((f2 + 1.0f) * (0.5f * kBins))] += increment;
      row[2 * kBins + binOf((f3 + 1.0f) * (0.5f * kBins))] += increment;
    }
  }

  const float nan = std::numeric_limits<float>::quiet_NaN();
  FeatureMatrix out(static_cast<Eigen::Index>(n), kDims);
  if (valid)
    valid->assign(n, 0);
#pragma omp parallel for schedule(dynamic, 64)
  for (std::int64_t s = 0; s < static_cast<std::int64_t>(n); ++s) {
    const std::size_t i = static_cast<std::size_t>(s);
    float* h = out.row(s).data();
    std::fill(h, h + kDims, 0.0f);
    double sum[3] = {0.0, 0.0, 0.0};
    if (normals[i].allFinite()) {
      const int k = neighbourhoods.size(i);
      const int* nb = neighbourhoods.indices(i);
      const float* d2 = neighbourhoods.squaredDistances(i);
      for (int m = 0; m < k; ++m) {
        if (d2[m] == 0.0f)
          continue;
        const float weight = 1.0f / d2[m];
        const float* row = spfh.row(nb[m]).data();
        for (int b = 0; b < kDims; ++b) {
          const float value = row[b] * weight;
          sum[b / kBins] += value;
          h[b] += value;
        }
      }
    }
    const bool usable = sum[0] > 0.0 && sum[1] > 0.0 && sum[2] > 0.0;
    if (!usable) {
      std::fill(h, h + kDims, nan);
      continue;
    }
    for (int b = 0; b < kDims; ++b)
      h[b] = static_cast<float>(h[b] * (100.0 / sum[b / kBins]));
    if (valid)
      (*valid)[i] = 1;
  }
  return out;
}

namespace {

template <typename PointT>
bool copyInputNormals(const pcl::PointCloud<PointT>& cloud, std::vector<Eigen::Vector3f>& normals)
{
  if constexpr (pcl::traits::has_normal_v<PointT>) {
    normals.resize(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const Eigen::Vector3f n(cloud[i].normal_x, cloud[i].normal_y, cloud[i].normal_z);
      if (!n.allFinite() || !(n.squaredNorm() > 0.0f))
        return false;
      normals[i] = n.normalized();
    }
    return true;
  } else {
    (void)cloud;
    (void)normals;
    return false;
  }
}

} // namespace

template <typename PointT>
pcl::PointCloud<pcl::FPFHSignature33>::Ptr computeFpfh(const typename pcl::PointCloud<PointT>::ConstPtr& cloud,
                                                       const FpfhOptions& options, std::vector<char>* valid,
                                                       FeatureMatrix* descriptors, std::vector<Eigen::Vector3f>* normals_out)
{
  if (!cloud)
    throw std::invalid_argument("computeFpfh: null cloud");
  if (!(options.normal_radius > 0.0) || !(options.feature_radius > 0.0) || !std::isfinite(options.normal_radius) ||
      !std::isfinite(options.feature_radius))
    throw std::invalid_argument("computeFpfh: radii must be positive");
  const ThreadCount threads(options.threads);
  std::vector<Eigen::Vector3f> points(cloud->size());
  for (std::size_t i = 0; i < cloud->size(); ++i)
    points[i] = (*cloud)[i].getVector3fMap();
  // One search at the larger radius; the normals read its inner prefix.
  const float feature_radius = static_cast<float>(options.feature_radius);
  const float normal_radius = static_cast<float>(std::min(options.normal_radius, options.feature_radius));
  const RadiusNeighbourhoods neighbourhoods(points, feature_radius, normal_radius);

  std::vector<Eigen::Vector3f> normals;
  bool coplanar_rule = false;
  if (!(options.use_input_normals && copyInputNormals(*cloud, normals))) {
    normals = estimateNormals(points, neighbourhoods);
    switch (options.orientation) {
    case NormalOrientation::Neighbourhood:
      orientTowardNeighbourhood(points, normals, neighbourhoods);
      coplanar_rule = true;
      break;
    case NormalOrientation::SensorOrigin:
      orientTowardViewpoint(points, normals, cloud->sensor_origin_.template head<3>());
      break;
    }
  }
  std::vector<char> ok;
  FeatureMatrix m = fpfhDescriptors(points, normals, neighbourhoods, coplanar_rule, &ok);

  auto features = pcl::make_shared<pcl::PointCloud<pcl::FPFHSignature33>>();
  features->resize(cloud->size());
  for (std::size_t i = 0; i < cloud->size(); ++i)
    std::copy_n(m.row(static_cast<Eigen::Index>(i)).data(), kDims, (*features)[i].histogram);
  features->is_dense = std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
  if (valid)
    *valid = std::move(ok);
  if (descriptors)
    *descriptors = std::move(m);
  if (normals_out)
    *normals_out = std::move(normals);
  return features;
}

template <typename PointT>
std::vector<Eigen::Vector3f> voxelNormals(const pcl::PointCloud<PointT>& cloud, double radius)
{
  if (!(radius > 0.0) || !std::isfinite(radius))
    throw std::invalid_argument("voxelNormals: the radius must be positive");
  std::vector<Eigen::Vector3f> points(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    points[i] = cloud[i].getVector3fMap();
  const RadiusNeighbourhoods neighbourhoods(points, static_cast<float>(radius), static_cast<float>(radius));
  return estimateNormals(points, neighbourhoods);
}

template PCL_DGR_INSTANTIATION pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr&, const FpfhOptions&, std::vector<char>*,
                           FeatureMatrix*, std::vector<Eigen::Vector3f>*);
template PCL_DGR_INSTANTIATION pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointXYZI>(const pcl::PointCloud<pcl::PointXYZI>::ConstPtr&, const FpfhOptions&, std::vector<char>*,
                            FeatureMatrix*, std::vector<Eigen::Vector3f>*);
template PCL_DGR_INSTANTIATION pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>::ConstPtr&, const FpfhOptions&,
                              std::vector<char>*, FeatureMatrix*, std::vector<Eigen::Vector3f>*);
template PCL_DGR_INSTANTIATION pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointNormal>(const pcl::PointCloud<pcl::PointNormal>::ConstPtr&, const FpfhOptions&,
                              std::vector<char>*, FeatureMatrix*, std::vector<Eigen::Vector3f>*);
template PCL_DGR_INSTANTIATION std::vector<Eigen::Vector3f> voxelNormals<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>&, double);
template PCL_DGR_INSTANTIATION std::vector<Eigen::Vector3f> voxelNormals<pcl::PointXYZI>(const pcl::PointCloud<pcl::PointXYZI>&, double);
template PCL_DGR_INSTANTIATION std::vector<Eigen::Vector3f> voxelNormals<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>&, double);
template PCL_DGR_INSTANTIATION std::vector<Eigen::Vector3f> voxelNormals<pcl::PointNormal>(const pcl::PointCloud<pcl::PointNormal>&, double);

} // namespace frontend
} // namespace pcl_dgr
