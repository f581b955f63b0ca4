#pragma once

#include <pcl_dgr/frontend/voxel_downsample.h>

#include <pcl/common/point_tests.h>

#include <stdexcept>

namespace pcl_dgr {
namespace frontend {

template <typename PointT>
pcl::Indices finiteIndices(const pcl::PointCloud<PointT>& cloud)
{
  pcl::Indices idx;
  idx.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (pcl::isFinite(cloud[i]))
      idx.push_back(static_cast<pcl::index_t>(i));
  return idx;
}

template <typename PointT>
FrontEndCloud<PointT> prepareCloud(const typename pcl::PointCloud<PointT>::ConstPtr& cloud,
                                   const FrontEndOptions& options)
{
  FrontEndCloud<PointT> out;
  out.kept = options.downsample ? voxelDownsampleIndices(*cloud, options.voxel_size) : finiteIndices(*cloud);
  out.voxels = pcl::make_shared<pcl::PointCloud<PointT>>(*cloud, out.kept);
  if (options.descriptor == Descriptor::Fcgf) {
    const FcgfNetwork::Ptr fcgf = options.fcgfNetwork();
    if (!fcgf)
      throw std::runtime_error("FCGF descriptors asked for, but none was given and this build ships no FCGF model");
    std::vector<Eigen::Vector3f> points;
    points.reserve(out.voxels->size());
    for (const PointT& p : *out.voxels)
      points.push_back(p.getVector3fMap());
    out.descriptors = fcgf->describe(points, options.voxel_size);
    out.valid.assign(points.size(), 1);
    return out;
  }
  out.features = computeFpfh<PointT>(out.voxels, options.fpfh(), &out.valid, &out.descriptors);
  return out;
}

} // namespace frontend
} // namespace pcl_dgr
