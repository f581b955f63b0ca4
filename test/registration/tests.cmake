# Tests of the registration room: the PCL-facing classes, on real scans (paths relative to test/).
pcl_dgr_add_test_executable(test_registration LABEL registration
  SOURCES registration/test_weighted_procrustes_estimation.cpp registration/test_dgr_registration_api.cpp
          registration/test_dgr_registration_real.cpp
          registration/test_correspondence_rejector_convnet6d.cpp registration/test_frame_invariance.cpp
          registration/test_coarse_to_fine.cpp registration/test_outdoor.cpp registration/test_prerejective_interface.cpp
          registration/test_register_pair.cpp
  LINK pcl_dgr pcl_dgr_training pcl_registration)
pcl_dgr_allow_eigen_svd_false_positive(registration/test_weighted_procrustes_estimation.cpp
                                       registration/test_correspondence_rejector_convnet6d.cpp)
