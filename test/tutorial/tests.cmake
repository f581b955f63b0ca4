# PCL's alignment tutorial, one source compiled once per aligner class (only the class name differs).
foreach(aligner prerejective dgr)
  add_executable(tutorial_alignment_${aligner} tutorial/tutorial_alignment.cpp)
  target_compile_options(tutorial_alignment_${aligner} PRIVATE ${PCL_DGR_WARNINGS})
  target_link_libraries(tutorial_alignment_${aligner} PRIVATE pcl_dgr pcl_features pcl_filters pcl_io pcl_registration)
endforeach()
target_compile_definitions(tutorial_alignment_prerejective PRIVATE TUTORIAL_ALIGNER=pcl::SampleConsensusPrerejective)
target_compile_definitions(tutorial_alignment_dgr PRIVATE TUTORIAL_ALIGNER=pcl::DGRRegistration)
pcl_dgr_allow_eigen_svd_false_positive(tutorial/tutorial_alignment.cpp)
add_test(NAME tutorial.prerejective COMMAND tutorial_alignment_prerejective "${PCL_DGR_DATA_DIR}")
add_test(NAME tutorial.dgr COMMAND tutorial_alignment_dgr "${PCL_DGR_DATA_DIR}" --check-pose)
add_test(NAME tutorial.dgr_default_through_registration COMMAND tutorial_alignment_dgr "${PCL_DGR_DATA_DIR}"
  --default-registration --pose-only)
set_tests_properties(tutorial.prerejective tutorial.dgr tutorial.dgr_default_through_registration PROPERTIES LABELS tutorial)

# Every C++ snippet of the README is compiled (and linked), so that none drifts from the API.
find_program(PCL_DGR_SNIPPET_PYTHON python3 REQUIRED)
set(_snippet_dir ${CMAKE_CURRENT_BINARY_DIR}/readme_snippets)
execute_process(COMMAND ${PCL_DGR_SNIPPET_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/readme_snippets.py
                        ${PROJECT_SOURCE_DIR}/README.md ${_snippet_dir}
                OUTPUT_VARIABLE _snippets OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _snippet_rc)
if(NOT _snippet_rc EQUAL 0 OR _snippets STREQUAL "")
  message(FATAL_ERROR "scripts/readme_snippets.py found no C++ snippet in README.md")
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/README.md)
foreach(snippet ${_snippets})
  get_filename_component(_name ${snippet} NAME_WE)
  add_executable(${_name} ${snippet})
  target_include_directories(${_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tutorial)
  target_link_libraries(${_name} PRIVATE pcl_dgr pcl_dgr_multiway)
endforeach()
