# Sources of the multiway room (pose graph with Ceres, multi-way registration), relative to pcl_dgr/.
set(PCL_DGR_MULTIWAY_SOURCES
  src/multiway/pose_graph.cpp
  src/multiway/dgr_multiway_registration.cpp
)
