# Sources of the sparse room, relative to pcl_dgr/.
set(PCL_DGR_SPARSE_SOURCES
  src/sparse/activation.cpp
  src/sparse/basic_block.cpp
  src/sparse/batch_norm.cpp
  src/sparse/checksum.cpp
  src/sparse/convolution.cpp
  src/sparse/coordinate_manager.cpp
  src/sparse/coordinate_set.cpp
  src/sparse/gemm.cpp
  src/sparse/kernel_map.cpp
  src/sparse/model_file.cpp
  src/sparse/parameter.cpp
  src/sparse/resunet.cpp
  src/sparse/sparse_tensor.cpp
)
# Training only (pcl_dgr::training): the optimisers. The backward passes stay with the layers:
# the input gradient of a convolution is the transposed convolution that inference runs too.
set(PCL_DGR_SPARSE_TRAINING_SOURCES
  src/sparse/optimizer.cpp
)
