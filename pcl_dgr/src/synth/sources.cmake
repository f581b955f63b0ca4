# Sources of the synth room, relative to pcl_dgr/.
set(PCL_DGR_SYNTH_SOURCES
  src/synth/scene.cpp
  src/synth/scene_generator.cpp
  src/synth/room_shell.cpp
  src/synth/furniture_placement.cpp
  src/synth/furniture_cabinets.cpp
  src/synth/furniture_seating.cpp
  src/synth/furniture_extras.cpp
  src/synth/furnishing.cpp
  src/synth/clutter.cpp
  src/synth/wall_ceiling_decor.cpp
  src/synth/sensor.cpp
  src/synth/trajectory.cpp
  src/synth/fusion.cpp
  src/synth/overlap.cpp
  src/synth/dataset.cpp
)
