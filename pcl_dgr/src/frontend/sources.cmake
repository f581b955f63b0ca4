# Sources of the frontend room (voxels, FPFH, feature matching; PCL), relative to pcl_dgr/.
set(PCL_DGR_FRONTEND_SOURCES
  src/frontend/fpfh_features.cpp
  src/frontend/feature_matching.cpp
  src/frontend/nearest_descriptor.cpp
  src/frontend/radius_neighbourhoods.cpp
  src/frontend/surface_normals.cpp
)
