# Sources of the registration room (the PCL-facing classes), relative to pcl_dgr/.
set(PCL_DGR_REGISTRATION_SOURCES
  src/registration/dgr_parameters.cpp
  src/registration/default_weighting.cpp
  src/registration/dgr_registration.cpp
  src/registration/register_pair.cpp
  src/registration/correspondence_rejection_convnet6d.cpp
)
