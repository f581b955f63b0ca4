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
