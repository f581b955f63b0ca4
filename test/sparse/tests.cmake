# Tests of the sparse room (paths relative to test/).
pcl_dgr_add_test_executable(test_sparse LABEL sparse
  SOURCES sparse/test_coordinates.cpp sparse/test_conventions.cpp sparse/test_gradients.cpp
          sparse/test_resunet.cpp sparse/test_model_file.cpp sparse/test_optimizer.cpp
  LINK pcl_dgr_sparse pcl_dgr_sparse_training)
