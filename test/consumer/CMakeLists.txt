# A downstream project that uses an installed pcl_dgr through find_package. It declares only CXX on
# purpose: pcl_dgr's package config must enable C itself for Debian 12's PCL.
cmake_minimum_required(VERSION 3.16)
project(pcl_dgr_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(pcl_dgr 0.1 REQUIRED)
add_executable(pcl_dgr_consumer main.cpp)
target_link_libraries(pcl_dgr_consumer PRIVATE pcl_dgr::pcl_dgr)
