# A downstream project that uses the multiway component of an installed pcl_dgr:
# find_package(pcl_dgr COMPONENTS multiway) and pcl_dgr::multiway (Ceres stays private to it).
cmake_minimum_required(VERSION 3.16)
project(pcl_dgr_multiway_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(pcl_dgr 0.1 REQUIRED COMPONENTS multiway)
add_executable(pcl_dgr_multiway_consumer main.cpp)
target_link_libraries(pcl_dgr_multiway_consumer PRIVATE pcl_dgr::multiway)
