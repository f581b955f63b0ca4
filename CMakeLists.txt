cmake_minimum_required(VERSION 3.16)
# C is enabled on purpose: Debian 12's PCLConfig pulls VTK, whose VTK::mpi target needs MPI::MPI_C.
project(pcl_dgr VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(PCL_DGR_BUILD_TESTS "Build the Catch2 test suite" ON)
option(PCL_DGR_BUILD_EXAMPLES "Build the command-line tools in examples/" ON)
option(PCL_DGR_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(PCL_DGR_USE_OPENMP "Parallelise loops with OpenMP" ON)
option(PCL_DGR_WITH_OPEN3D "Add Open3D peers to the benchmark when Open3D is found" ON)
set(PCL_DGR_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. 'address,undefined'")
set(PCL_DGR_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the real scans and ground truth the tests and benchmarks read")

find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search features filters registration io sample_consensus)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# The pose graph of multi-way registration (Debian: libceres-dev).
find_package(Ceres 2.0 REQUIRED)
if(PCL_DGR_USE_OPENMP)
  find_package(OpenMP REQUIRED)
endif()

# Debian's PCL is built without -march=native. Mixing instruction sets changes Eigen's static
# alignment and so the layout of PCL classes (segfaults). Refuse a PCL that was built otherwise.
get_target_property(_pcl_common_opts pcl_common INTERFACE_COMPILE_OPTIONS)
if(_pcl_common_opts MATCHES "march=native")
  message(FATAL_ERROR "This PCL was built with -march=native; pcl_dgr must be built with the same flags. "
                      "Rebuild PCL without it or add -march=native to CMAKE_CXX_FLAGS consistently.")
endif()
if(CMAKE_CXX_FLAGS MATCHES "march=native|-mavx")
  message(FATAL_ERROR "Do not build pcl_dgr with -march=native/-mavx: Debian's PCL is built without it "
                      "and mixing breaks Eigen alignment.")
endif()

set(PCL_DGR_WARNINGS -Wall -Wextra)
# GCC 12 reports -Warray-bounds inside Eigen's SSE loads wherever PCL's TransformationEstimationSVD
# (pulled in by ICP and SampleConsensusPrerejective) is instantiated: a known false positive of that
# compiler (Eigen reads a Vector3f through a masked 16-byte packet). Only the translation units that
# instantiate it are exempted, by name, so the warning stays on everywhere else. Its instantiation
# over 32-d FCGF descriptors adds a -Wuse-after-free of the same kind: every frame of the report is
# Eigen's own inlined storage code ((Matrix3f * MatrixXf - MatrixXf).squaredNorm()).
function(pcl_dgr_allow_eigen_svd_false_positive)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12)
    set_source_files_properties(${ARGN} DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} PROPERTIES COMPILE_OPTIONS
                                "-Wno-array-bounds;-Wno-use-after-free")
  endif()
endfunction()
if(PCL_DGR_SANITIZE)
  add_compile_options(-fsanitize=${PCL_DGR_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${PCL_DGR_SANITIZE})
  # Under AddressSanitizer Eigen stops trusting malloc's alignment and switches to its own aligned
  # allocator, while Debian's PCL libraries (built without ASan) free Eigen buffers with plain free():
  # a buffer allocated in our code and released inside libpcl_features is a bad free. Keep the
  # allocator PCL uses (glibc and ASan malloc both align to 16 bytes, all Eigen needs without AVX).
  if(PCL_DGR_SANITIZE MATCHES "address")
    add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  endif()
endif()

if(NOT EXISTS "${PCL_DGR_DATA_DIR}")
  message(WARNING "PCL_DGR_DATA_DIR='${PCL_DGR_DATA_DIR}' does not exist: the tests that read real scans "
                  "will fail. Point -DPCL_DGR_DATA_DIR at the shared data folder.")
endif()

include(GNUInstallDirs)
# Installed tools find the installed libraries beside them, wherever the prefix is.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
add_subdirectory(pcl_dgr)

if(PCL_DGR_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(PCL_DGR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(test)
endif()
if(PCL_DGR_BUILD_FUZZERS)
  add_subdirectory(test/fuzz)
endif()

# Package config so that find_package(pcl_dgr) works downstream.
include(CMakePackageConfigHelpers)
set(PCL_DGR_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/pcl_dgr)
install(EXPORT pcl_dgrTargets NAMESPACE pcl_dgr:: DESTINATION ${PCL_DGR_CMAKE_DIR})
configure_package_config_file(cmake/pcl_dgrConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/pcl_dgrConfig.cmake INSTALL_DESTINATION ${PCL_DGR_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/pcl_dgrConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/pcl_dgrConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/pcl_dgrConfigVersion.cmake
  DESTINATION ${PCL_DGR_CMAKE_DIR})
