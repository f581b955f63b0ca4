#pragma once
#include <string>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {

/// @brief Library version as "MAJOR.MINOR.PATCH".
std::string version();

} // namespace pcl_dgr

PCL_DGR_API_END
