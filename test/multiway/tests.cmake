# Tests of the multiway room: the pose graph on synthetic graphs, multi-way registration on the
# real redkitchen fragments (paths relative to test/).
pcl_dgr_add_test_executable(test_multiway LABEL multiway
  SOURCES multiway/test_pose_graph.cpp multiway/test_multiway_registration.cpp
  LINK pcl_dgr_multiway pcl_dgr_training)
