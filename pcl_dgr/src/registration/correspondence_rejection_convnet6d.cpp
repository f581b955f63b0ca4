// Explicit instantiations of CorrespondenceRejectorConvNet6D for the common point types.
#include <pcl_dgr/registration/impl/correspondence_rejection_convnet6d.hpp>

#include <pcl/point_types.h>

template class pcl::registration::CorrespondenceRejectorConvNet6D<pcl::PointXYZ>;
template class pcl::registration::CorrespondenceRejectorConvNet6D<pcl::PointXYZI>;
template class pcl::registration::CorrespondenceRejectorConvNet6D<pcl::PointXYZRGB>;
template class pcl::registration::CorrespondenceRejectorConvNet6D<pcl::PointNormal>;
