# Sources of the evaluation room (pose and trajectory errors, success rules; Eigen only), relative to pcl_dgr/.
set(PCL_DGR_EVALUATION_SOURCES
  src/evaluation/pose_error.cpp
  src/evaluation/trajectory_error.cpp
)
