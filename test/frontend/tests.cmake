# Tests of the frontend room (paths relative to test/).
pcl_dgr_add_test_executable(test_frontend LABEL frontend SOURCES frontend/test_frontend.cpp frontend/test_fpfh.cpp frontend/test_dominant_plane.cpp frontend/test_fcgf.cpp LINK pcl_dgr pcl_dgr_training pcl_features pcl_registration)
