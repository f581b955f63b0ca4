# Sources of the frontend room (voxels, FPFH, feature matching; PCL), relative to pcl_dgr/.
set(PCL_DGR_FRONTEND_SOURCES
  src/frontend/cloud_scale.cpp
  src/frontend/dominant_plane.cpp
  src/frontend/fcgf_estimation.cpp
  src/frontend/fcgf_features.cpp
  src/frontend/fpfh_features.cpp
  src/frontend/feature_matching.cpp
  src/frontend/nearest_descriptor.cpp
  src/frontend/radius_neighbourhoods.cpp
  src/frontend/surface_normals.cpp
  src/frontend/voxel_downsample.cpp
)
# The SPFH kernel computes in SIMD lanes with selects for its branches; errno on sqrt and
# trapping comparisons would forbid both (nothing here reads errno or floating-point traps).
set_source_files_properties(src/frontend/fpfh_features.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
