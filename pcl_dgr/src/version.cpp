#include <pcl_dgr/version.h>

namespace pcl_dgr {

std::string version() { return PCL_DGR_VERSION; }

} // namespace pcl_dgr
