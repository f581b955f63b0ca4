# Sources of the core room (DGR math on Eigen types; no PCL), relative to pcl_dgr/.
set(PCL_DGR_CORE_SOURCES
  src/core/rigid_transform.cpp
  src/core/weighted_procrustes.cpp
  src/core/rotation_6d.cpp
  src/core/robust_refinement.cpp
  src/core/correspondence_ransac.cpp
  src/core/compatibility_consensus.cpp
  src/core/dgr_solver.cpp
  src/core/candidate_pool_safeguard.cpp
  src/core/disjoint_consensus_safeguard.cpp
  src/core/radius_grid.cpp
  src/core/point_to_point_icp.cpp
  src/core/inlier_network.cpp
  src/core/registration_confidence.cpp
)
