# Sources of the registration room (the PCL-facing classes), relative to pcl_dgr/.
set(PCL_DGR_REGISTRATION_SOURCES
  src/registration/dgr_parameters.cpp
  src/registration/default_weighting.cpp
  src/registration/dgr_registration.cpp
  src/registration/register_pair.cpp
  src/registration/correspondence_rejection_convnet6d.cpp
)
# GCC 12 reports -Wuse-after-free inside Eigen's (Matrix3f * MatrixXf - MatrixXf).squaredNorm()
# once the FCGF instantiations (SampleConsensusPrerejective over 32-d descriptors) are compiled:
# every frame of the report is Eigen's own inlined storage code, a known false positive of that
# warning on Eigen 3.4, so it is silenced for this file only.
set_source_files_properties(src/registration/dgr_registration.cpp PROPERTIES COMPILE_OPTIONS "-Wno-use-after-free")
