#pragma once
/// @file The trained model shipped inside the library, and the weighting stage DGRRegistration
/// uses unless told otherwise.

#include <pcl_dgr/core/inlier_network.h>
#include <pcl_dgr/core/inlier_weighting.h>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {

/// The weighting stage of DGRRegistration::setWeighting(), under the library's namespace.
using InlierWeighting = core::InlierWeighting;
/// What a model file that is missing, truncated, of another version or corrupt throws.
using ModelFileError = sparse::ModelFileError;

/// @brief True when this build embeds a trained 6D inlier model.
bool hasDefaultInlierNetwork();

/// @brief The embedded model, loaded once and shared (thread-safe).
/// @throws ModelFileError if this build has none or it does not load.
core::InlierNetwork::Ptr defaultInlierNetwork();

/// @brief The default weighting stage of pcl::DGRRegistration: the embedded 6D network, or null
/// ("none": every pair goes to the safeguard) in a build without a model.
core::InlierWeighting::Ptr defaultWeighting();

} // namespace pcl_dgr

PCL_DGR_API_END
