find_package(Catch2 2.13 REQUIRED)
include(Catch)

# One Catch2 executable per room, so that each room's tests build against only what the room
# depends on (sparse and core tests need no PCL). The real data folder comes from the single
# cache variable PCL_DGR_DATA_DIR; test_support.h fails loudly when it is missing.
add_library(pcl_dgr_test_main STATIC test_main.cpp)
target_link_libraries(pcl_dgr_test_main PUBLIC Catch2::Catch2)
target_include_directories(pcl_dgr_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(pcl_dgr_test_main PUBLIC PCL_DGR_DATA_DIR="${PCL_DGR_DATA_DIR}")

function(pcl_dgr_add_test_executable name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LINK" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${PCL_DGR_WARNINGS})
  target_link_libraries(${name} PRIVATE pcl_dgr_test_main ${ARG_LINK})
  catch_discover_tests(${name} TEST_PREFIX "${ARG_LABEL}." PROPERTIES LABELS ${ARG_LABEL})
endfunction()

include(sparse/tests.cmake)
include(core/tests.cmake)
include(synth/tests.cmake)
include(io/tests.cmake)
include(frontend/tests.cmake)
include(registration/tests.cmake)
include(train/tests.cmake)
include(multiway/tests.cmake)
include(tools/tests.cmake)
include(tutorial/tests.cmake)
