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
