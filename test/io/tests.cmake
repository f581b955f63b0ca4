# Tests of the io room (paths relative to test/).
pcl_dgr_add_test_executable(test_io LABEL io SOURCES io/test_point_cloud_io.cpp LINK pcl_dgr pcl_io)
