// Explicit instantiations of pcl::DGRRegistration for the common point types. Other types, mixed
// source and target types included: define PCL_NO_PRECOMPILE before including dgr_registration.h
// (the prerejective safeguard needs PointSource == PointTarget, as PCL 1.13's class does).
#include <pcl_dgr/registration/impl/dgr_registration.hpp>

#include <pcl/kdtree/impl/kdtree_flann.hpp>

template class pcl::DGRRegistration<pcl::PointXYZ, pcl::PointXYZ, pcl::FPFHSignature33>;
template class pcl::DGRRegistration<pcl::PointXYZI, pcl::PointXYZI, pcl::FPFHSignature33>;
template class pcl::DGRRegistration<pcl::PointXYZRGB, pcl::PointXYZRGB, pcl::FPFHSignature33>;
template class pcl::DGRRegistration<pcl::PointNormal, pcl::PointNormal, pcl::FPFHSignature33>;
template class pcl::DGRRegistration<pcl::PointXYZ, pcl::PointXYZ, pcl::FCGFSignature32>;
template class pcl::DGRRegistration<pcl::PointNormal, pcl::PointNormal, pcl::FCGFSignature32>;
// The k-d tree SampleConsensusPrerejective (the base class) builds over FCGF descriptors: PCL
// precompiles it only for its own descriptor types.
template class pcl::KdTreeFLANN<pcl::FCGFSignature32>;
