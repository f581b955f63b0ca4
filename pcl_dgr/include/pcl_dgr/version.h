#pragma once
#include <string>

namespace pcl_dgr {

/// @brief Library version as "MAJOR.MINOR.PATCH".
std::string version();

} // namespace pcl_dgr
