#include <pcl_dgr/frontend/fpfh_features.h>

#include <pcl/common/io.h>
#include <pcl/features/fpfh_omp.h>
#include <pcl/features/normal_3d_omp.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace pcl_dgr {
namespace frontend {

namespace {

template <typename PointT>
bool copyInputNormals(const pcl::PointCloud<PointT>& cloud, pcl::PointCloud<pcl::Normal>& normals)
{
  if constexpr (pcl::traits::has_normal_v<PointT>) {
    normals.resize(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const auto& p = cloud[i];
      if (!std::isfinite(p.normal_x) || !std::isfinite(p.normal_y) || !std::isfinite(p.normal_z))
        return false;
      normals[i].normal_x = p.normal_x;
      normals[i].normal_y = p.normal_y;
      normals[i].normal_z = p.normal_z;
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
                                                       const FpfhOptions& options, std::vector<char>* valid)
{
  if (!cloud)
    throw std::invalid_argument("computeFpfh: null cloud");
  if (!(options.normal_radius > 0.0) || !(options.feature_radius > 0.0))
    throw std::invalid_argument("computeFpfh: radii must be positive");
  auto features = pcl::make_shared<pcl::PointCloud<pcl::FPFHSignature33>>();
  if (cloud->empty()) {
    if (valid)
      valid->clear();
    return features;
  }

  // Features are computed on xyz only so that every point type goes through PCL's precompiled
  // <PointXYZ, Normal, FPFHSignature33> instantiation.
  auto xyz = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::copyPointCloud(*cloud, *xyz);
  auto tree = pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(xyz);

  auto normals = pcl::make_shared<pcl::PointCloud<pcl::Normal>>();
  if (!(options.use_input_normals && copyInputNormals(*cloud, *normals))) {
    pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(options.threads);
    ne.setInputCloud(xyz);
    ne.setSearchMethod(tree);
    ne.setRadiusSearch(options.normal_radius);
    ne.setViewPoint(0.0f, 0.0f, 0.0f);
    ne.compute(*normals);
  }

  pcl::FPFHEstimationOMP<pcl::PointXYZ, pcl::Normal, pcl::FPFHSignature33> fpfh(options.threads);
  fpfh.setInputCloud(xyz);
  fpfh.setInputNormals(normals);
  fpfh.setSearchMethod(tree);
  fpfh.setRadiusSearch(options.feature_radius);
  fpfh.compute(*features);

  // A point without enough neighbours has no normal; PCL then still returns a finite (all-zero)
  // histogram, which would match every other such point. Mark those invalid, with NaN entries.
  for (std::size_t i = 0; i < features->size(); ++i) {
    auto& h = (*features)[i].histogram;
    const auto& n = (*normals)[i];
    float sum = 0.0f;
    bool finite = std::isfinite(n.normal_x) && std::isfinite(n.normal_y) && std::isfinite(n.normal_z);
    for (float v : h) {
      finite = finite && std::isfinite(v);
      sum += v;
    }
    if (!finite || !(sum > 0.0f))
      std::fill(std::begin(h), std::end(h), std::numeric_limits<float>::quiet_NaN());
  }
  if (valid) {
    valid->assign(features->size(), 1);
    for (std::size_t i = 0; i < features->size(); ++i)
      (*valid)[i] = std::isfinite((*features)[i].histogram[0]) ? 1 : 0;
  }
  return features;
}

template pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointXYZ>(const pcl::PointCloud<pcl::PointXYZ>::ConstPtr&, const FpfhOptions&, std::vector<char>*);
template pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointXYZI>(const pcl::PointCloud<pcl::PointXYZI>::ConstPtr&, const FpfhOptions&, std::vector<char>*);
template pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointXYZRGB>(const pcl::PointCloud<pcl::PointXYZRGB>::ConstPtr&, const FpfhOptions&, std::vector<char>*);
template pcl::PointCloud<pcl::FPFHSignature33>::Ptr
computeFpfh<pcl::PointNormal>(const pcl::PointCloud<pcl::PointNormal>::ConstPtr&, const FpfhOptions&, std::vector<char>*);

} // namespace frontend
} // namespace pcl_dgr
