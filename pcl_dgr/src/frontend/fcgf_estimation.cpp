// Explicit instantiations of pcl::FCGFEstimation for the common point types; other types: define
// PCL_NO_PRECOMPILE before including fcgf_estimation.h.
#include <pcl_dgr/frontend/impl/fcgf_estimation.hpp>

template class pcl::FCGFEstimation<pcl::PointXYZ, pcl::FCGFSignature32>;
template class pcl::FCGFEstimation<pcl::PointXYZI, pcl::FCGFSignature32>;
template class pcl::FCGFEstimation<pcl::PointXYZRGB, pcl::FCGFSignature32>;
template class pcl::FCGFEstimation<pcl::PointNormal, pcl::FCGFSignature32>;
