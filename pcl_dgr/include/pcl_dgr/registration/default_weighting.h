#pragma once
/// @file The weighting stage DGRRegistration uses unless told otherwise.

#include <pcl_dgr/core/inlier_weighting.h>

namespace pcl_dgr {

/// @brief The default weighting stage of pcl::DGRRegistration. Null means "none" (every pair goes
/// to the safeguard).
core::InlierWeighting::Ptr defaultWeighting();

} // namespace pcl_dgr
