// Explicit instantiations of pcl::DGRRegistration for the common point types. Each instantiates
// SampleConsensusPrerejective with PointSource == PointTarget only (mixed types do not compile in
// PCL 1.13). Other types: define PCL_NO_PRECOMPILE before including dgr_registration.h.
#include <pcl_dgr/registration/impl/dgr_registration.hpp>

template class pcl::DGRRegistration<pcl::PointXYZ, pcl::FPFHSignature33>;
template class pcl::DGRRegistration<pcl::PointXYZI, pcl::FPFHSignature33>;
template class pcl::DGRRegistration<pcl::PointXYZRGB, pcl::FPFHSignature33>;
template class pcl::DGRRegistration<pcl::PointNormal, pcl::FPFHSignature33>;
