# Tests of the core room (paths relative to test/).
pcl_dgr_add_test_executable(test_core LABEL core
  SOURCES core/test_weighted_procrustes.cpp core/test_rotation_6d.cpp core/test_robust_refinement.cpp
          core/test_correspondence_ransac.cpp core/test_point_to_point_icp.cpp
          core/test_dgr_solver.cpp core/test_candidate_pool_safeguard.cpp core/test_compatibility_consensus.cpp
          core/test_disjoint_consensus_safeguard.cpp
  LINK pcl_dgr_core pcl_dgr_sparse)
