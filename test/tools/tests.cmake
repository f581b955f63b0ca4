# The command-line tools, end to end on real data (exit codes and output layout).
if(TARGET pcl_dgr_benchmark)
  add_test(NAME tools.benchmark COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tools/benchmark_smoke.sh
           $<TARGET_FILE:pcl_dgr_benchmark> ${PCL_DGR_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/benchmark_smoke_out)
  set_tests_properties(tools.benchmark PROPERTIES LABELS tools)
endif()
if(TARGET pcl_dgr_multiway_tool AND TARGET multiway_reconstruction)
  add_test(NAME tools.multiway COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tools/multiway_smoke.sh
           $<TARGET_FILE:pcl_dgr_multiway_tool> $<TARGET_FILE:multiway_reconstruction> ${PCL_DGR_DATA_DIR}
           ${CMAKE_CURRENT_BINARY_DIR}/multiway_smoke_out)
  set_tests_properties(tools.multiway PROPERTIES LABELS tools)
endif()
if(TARGET pcl_dgr_feature_benchmark)
  add_test(NAME tools.feature_benchmark COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tools/feature_benchmark_smoke.sh
           $<TARGET_FILE:pcl_dgr_feature_benchmark> ${PCL_DGR_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/feature_benchmark_out)
  set_tests_properties(tools.feature_benchmark PROPERTIES LABELS tools)
endif()
set(_pcl_dgr_tools pcl_dgr_register alignment_dgr pcl_dgr_train pcl_dgr_benchmark pcl_dgr_bench_sparse pcl_dgr_synth_tool
    pcl_dgr_multiway_tool pcl_dgr_multiway_benchmark multiway_reconstruction pcl_dgr_feature_benchmark)
set(_pcl_dgr_tool_files)
foreach(_tool IN LISTS _pcl_dgr_tools)
  if(TARGET ${_tool})
    list(APPEND _pcl_dgr_tool_files $<TARGET_FILE:${_tool}>)
  endif()
endforeach()
add_test(NAME tools.common_flags COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/tools/common_flags.sh ${_pcl_dgr_tool_files})
set_tests_properties(tools.common_flags PROPERTIES LABELS tools)
