# PCL's alignment tutorial built against the installed pcl_dgr, once per aligner class: the same
# source (test/tutorial/tutorial_alignment.cpp) with pcl::SampleConsensusPrerejective and with
# pcl::DGRRegistration, nothing else changed.
cmake_minimum_required(VERSION 3.16)
project(pcl_dgr_tutorial_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(pcl_dgr 0.1 REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common io features filters registration)
set(_source ${CMAKE_CURRENT_SOURCE_DIR}/../tutorial/tutorial_alignment.cpp)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(${_source} PROPERTIES COMPILE_OPTIONS -Wno-array-bounds) # Eigen SVD false positive (GCC 12)
endif()
foreach(aligner prerejective dgr)
  add_executable(tutorial_${aligner} ${_source})
  target_link_libraries(tutorial_${aligner} PRIVATE pcl_dgr::pcl_dgr pcl_features pcl_filters pcl_io pcl_registration)
endforeach()
target_compile_definitions(tutorial_prerejective PRIVATE TUTORIAL_ALIGNER=pcl::SampleConsensusPrerejective)
target_compile_definitions(tutorial_dgr PRIVATE TUTORIAL_ALIGNER=pcl::DGRRegistration)
