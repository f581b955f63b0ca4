// Explicit instantiations of the multi-way registration for the common point types.
#include <pcl_dgr/multiway/dgr_multiway_registration.h>

template class pcl::registration::DGRMultiwayRegistration<pcl::PointXYZ>;
template class pcl::registration::DGRMultiwayRegistration<pcl::PointXYZRGB>;
template class pcl::registration::DGRMultiwayRegistration<pcl::PointNormal>;
