# A downstream project that uses the training component of an installed pcl_dgr:
# find_package(pcl_dgr COMPONENTS training) and pcl_dgr::training.
cmake_minimum_required(VERSION 3.16)
project(pcl_dgr_training_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(pcl_dgr 0.1 REQUIRED COMPONENTS training)
add_executable(pcl_dgr_training_consumer main.cpp)
target_link_libraries(pcl_dgr_training_consumer PRIVATE pcl_dgr::training)
