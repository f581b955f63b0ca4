# Command-line tools. Each is a thin layer over the library.

function(pcl_dgr_add_tool name)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE ${PCL_DGR_WARNINGS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE pcl_dgr)
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

pcl_dgr_add_tool(pcl_dgr_register pcl_dgr_register.cpp)
pcl_dgr_add_tool(alignment_dgr alignment_dgr.cpp)
# PCL's tutorial keeps its own PCL front end (VoxelGrid, NormalEstimationOMP, FPFHEstimationOMP, pcd_io).
target_link_libraries(alignment_dgr PRIVATE pcl_features pcl_filters pcl_io)
pcl_dgr_add_tool(pcl_dgr_train pcl_dgr_train.cpp)
target_link_libraries(pcl_dgr_train PRIVATE pcl_dgr_training)

# The benchmark compares DGR with PCL's sample consensus and, when Debian's libopen3d-dev is
# installed, Open3D's RANSAC and FGR (an optional, benchmark-only dependency).
pcl_dgr_add_tool(pcl_dgr_benchmark pcl_dgr_benchmark.cpp benchmark/benchmark_data.cpp
  benchmark/benchmark_methods.cpp benchmark/benchmark_report.cpp benchmark/benchmark_open3d.cpp
  benchmark/benchmark_from_files.cpp)
# Descriptors side by side (FPFH, FCGF): feature-match recall, inlier ratio, registration recall.
pcl_dgr_add_tool(pcl_dgr_feature_benchmark pcl_dgr_feature_benchmark.cpp benchmark/benchmark_data.cpp)
target_link_libraries(pcl_dgr_feature_benchmark PRIVATE pcl_dgr_training)
# Plots need Debian's python3-matplotlib, which belongs to /usr/bin/python3: prefer it to any other
# python3 on the PATH (pyenv, venvs).
find_program(PCL_DGR_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(PCL_DGR_PYTHON3 python3)
target_compile_definitions(pcl_dgr_benchmark PRIVATE PCL_DGR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PCL_DGR_PYTHON="${PCL_DGR_PYTHON3}")
pcl_dgr_allow_eigen_svd_false_positive(benchmark/benchmark_methods.cpp)
target_link_libraries(pcl_dgr_benchmark PRIVATE pcl_dgr_training pcl_registration pcl_sample_consensus)
if(PCL_DGR_WITH_OPEN3D)
  find_package(Open3D QUIET)
  if(Open3D_FOUND)
    message(STATUS "pcl_dgr_benchmark: Open3D ${Open3D_VERSION} found, its peers are included")
    target_link_libraries(pcl_dgr_benchmark PRIVATE Open3D::Open3D)
    target_compile_definitions(pcl_dgr_benchmark PRIVATE PCL_DGR_HAVE_OPEN3D)
  else()
    message(STATUS "pcl_dgr_benchmark: Open3D not found (apt-get install libopen3d-dev), its peers are skipped")
  endif()
endif()

# Sparse engine benchmark (sparse room): only the engine and PCL's PLY reader, so it builds
# independently of the rest of the library.
add_executable(pcl_dgr_bench_sparse pcl_dgr_bench_sparse.cpp)
target_compile_options(pcl_dgr_bench_sparse PRIVATE ${PCL_DGR_WARNINGS})
target_include_directories(pcl_dgr_bench_sparse PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(pcl_dgr_bench_sparse PRIVATE pcl_dgr pcl_dgr_sparse pcl_dgr_sparse_training pcl_io pcl_common)
target_compile_definitions(pcl_dgr_bench_sparse PRIVATE PCL_DGR_DATA_DIR="${PCL_DGR_DATA_DIR}")

# Synthetic dataset generator (synth room). The target is not called pcl_dgr_synth because that
# name belongs to the room's object library; the executable is.
pcl_dgr_add_tool(pcl_dgr_synth_tool pcl_dgr_synth.cpp)
set_target_properties(pcl_dgr_synth_tool PROPERTIES OUTPUT_NAME pcl_dgr_synth)
target_link_libraries(pcl_dgr_synth_tool PRIVATE pcl_dgr_training)

# Multi-way registration (multiway component: pose graph with Ceres).
# The target is pcl_dgr_multiway_tool because pcl_dgr_multiway names the library; the executable is not.
pcl_dgr_add_tool(pcl_dgr_multiway_tool pcl_dgr_multiway.cpp)
set_target_properties(pcl_dgr_multiway_tool PROPERTIES OUTPUT_NAME pcl_dgr_multiway)
target_link_libraries(pcl_dgr_multiway_tool PRIVATE pcl_dgr_multiway)
# Its benchmark: pcl_dgr multi-way, the same graph by plain least squares, and Open3D's recipe.
pcl_dgr_add_tool(pcl_dgr_multiway_benchmark pcl_dgr_multiway_benchmark.cpp benchmark/multiway_open3d.cpp)
target_link_libraries(pcl_dgr_multiway_benchmark PRIVATE pcl_dgr_multiway)
target_compile_definitions(pcl_dgr_multiway_benchmark PRIVATE PCL_DGR_DATA_DIR="${PCL_DGR_DATA_DIR}")
if(PCL_DGR_WITH_OPEN3D AND Open3D_FOUND)
  target_link_libraries(pcl_dgr_multiway_benchmark PRIVATE Open3D::Open3D)
  target_compile_definitions(pcl_dgr_multiway_benchmark PRIVATE PCL_DGR_HAVE_OPEN3D)
endif()
# Example: a scene rebuilt from its fragments, drawn from above (PNG).
pcl_dgr_add_tool(multiway_reconstruction multiway_reconstruction.cpp)
target_link_libraries(multiway_reconstruction PRIVATE pcl_dgr_multiway)
