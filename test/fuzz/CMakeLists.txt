# libFuzzer targets (clang only), enabled with -DPCL_DGR_BUILD_FUZZERS=ON (scripts/fuzz.sh runs them):
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang -DPCL_DGR_BUILD_FUZZERS=ON
#   cmake --build build-fuzz --target fuzz_model_file fuzz_model_file_seeds fuzz_cloud_file fuzz_cloud_file_seeds
#   mkdir -p corpus && build-fuzz/test/fuzz/fuzz_model_file_seeds corpus
#   build-fuzz/test/fuzz/fuzz_model_file -max_total_time=240 -rss_limit_mb=2048 corpus
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PCL_DGR_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

# The sparse sources are compiled straight into the fuzzer (with its instrumentation), without OpenMP.
include(${PROJECT_SOURCE_DIR}/pcl_dgr/src/sparse/sources.cmake)
set(_pcl_dgr_fuzz_sparse_sources ${PCL_DGR_SPARSE_SOURCES})
list(TRANSFORM _pcl_dgr_fuzz_sparse_sources PREPEND ${PROJECT_SOURCE_DIR}/pcl_dgr/)

add_executable(fuzz_model_file fuzz_model_file.cpp ${_pcl_dgr_fuzz_sparse_sources})
target_include_directories(fuzz_model_file PRIVATE ${PROJECT_SOURCE_DIR}/pcl_dgr/include)
target_link_libraries(fuzz_model_file PRIVATE Eigen3::Eigen)
target_compile_definitions(fuzz_model_file PRIVATE FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)
target_compile_options(fuzz_model_file PRIVATE ${PCL_DGR_WARNINGS} -g -fsanitize=fuzzer,address,undefined
                       -fno-sanitize-recover=undefined)
target_link_options(fuzz_model_file PRIVATE -fsanitize=fuzzer,address,undefined)

# Seed corpus generator: a few tiny valid model files.
add_executable(fuzz_model_file_seeds make_seed_corpus.cpp ${_pcl_dgr_fuzz_sparse_sources})
target_include_directories(fuzz_model_file_seeds PRIVATE ${PROJECT_SOURCE_DIR}/pcl_dgr/include)
target_link_libraries(fuzz_model_file_seeds PRIVATE Eigen3::Eigen)

# The PLY/PCD readers, compiled into the fuzzer with its instrumentation (PCL's blob type and
# conversions are headers; pcl_common is linked as Debian built it).
set(_pcl_dgr_fuzz_io_sources ${PROJECT_SOURCE_DIR}/pcl_dgr/src/io/ply_format.cpp ${PROJECT_SOURCE_DIR}/pcl_dgr/src/io/pcd_format.cpp)
add_executable(fuzz_cloud_file fuzz_cloud_file.cpp ${_pcl_dgr_fuzz_io_sources})
target_include_directories(fuzz_cloud_file PRIVATE ${PROJECT_SOURCE_DIR}/pcl_dgr/include)
target_include_directories(fuzz_cloud_file SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(fuzz_cloud_file PRIVATE Eigen3::Eigen pcl_common)
target_compile_options(fuzz_cloud_file PRIVATE ${PCL_DGR_WARNINGS} -g -fsanitize=fuzzer,address,undefined
                       -fno-sanitize-recover=undefined)
target_link_options(fuzz_cloud_file PRIVATE -fsanitize=fuzzer,address,undefined)
add_executable(fuzz_cloud_file_seeds make_cloud_seeds.cpp)
