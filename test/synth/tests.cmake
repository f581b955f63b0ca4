# Tests of the synth room (paths relative to test/).
pcl_dgr_add_test_executable(test_synth LABEL synth
  SOURCES synth/test_random.cpp synth/test_scene.cpp synth/test_sensor.cpp synth/test_fusion_overlap.cpp
          synth/test_dataset.cpp synth/test_golden.cpp synth/test_sequence.cpp synth/test_object_scan.cpp
          synth/test_street_scan.cpp
  LINK pcl_dgr_synth)

# The command-line tool: usage errors, a tiny run and its output layout.
if(TARGET pcl_dgr_synth_tool)
  add_test(NAME synth.cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/synth/cli_smoke.sh
           $<TARGET_FILE:pcl_dgr_synth_tool> ${CMAKE_CURRENT_BINARY_DIR}/synth_cli_out)
  set_tests_properties(synth.cli PROPERTIES LABELS synth)
endif()
