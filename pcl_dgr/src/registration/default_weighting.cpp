#include <pcl_dgr/registration/default_weighting.h>

namespace pcl_dgr {

core::InlierWeighting::Ptr defaultWeighting()
{
  // No trained network ships yet: every problem goes to the safeguard.
  return nullptr;
}

} // namespace pcl_dgr
