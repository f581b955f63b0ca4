#include <pcl_dgr/registration/default_weighting.h>

#include <cstddef>
#include <mutex>

#ifdef PCL_DGR_HAVE_EMBEDDED_MODEL
// Defined by the generated embedded_model.c (.incbin of models/default_inlier_model.pdgr).
extern "C" const unsigned char pcl_dgr_embedded_model_begin[];
extern "C" const unsigned char pcl_dgr_embedded_model_end[];
#endif

namespace pcl_dgr {

bool hasDefaultInlierNetwork()
{
#ifdef PCL_DGR_HAVE_EMBEDDED_MODEL
  return true;
#else
  return false;
#endif
}

core::InlierNetwork::Ptr defaultInlierNetwork()
{
#ifdef PCL_DGR_HAVE_EMBEDDED_MODEL
  static std::once_flag once;
  static core::InlierNetwork::Ptr network;
  std::call_once(once, [] {
    const std::size_t size = static_cast<std::size_t>(pcl_dgr_embedded_model_end - pcl_dgr_embedded_model_begin);
    network = core::InlierNetwork::fromMemory(pcl_dgr_embedded_model_begin, size, /*static_buffer=*/true);
  });
  return network;
#else
  throw sparse::ModelFileError("this build of pcl_dgr has no embedded model (models/default_inlier_model.pdgr was "
                               "missing at configure time); load one with CorrespondenceRejectorConvNet6D(path)");
#endif
}

core::InlierWeighting::Ptr defaultWeighting()
{
  if (!hasDefaultInlierNetwork())
    return nullptr;
  return std::make_shared<core::ConvNet6DWeighting>(defaultInlierNetwork());
}

} // namespace pcl_dgr
