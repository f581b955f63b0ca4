# Sources of the synth room, relative to pcl_dgr/.
set(PCL_DGR_SYNTH_SOURCES
  src/synth/scene.cpp
  src/synth/scene_generator.cpp
  src/synth/sensor.cpp
  src/synth/trajectory.cpp
  src/synth/fusion.cpp
  src/synth/overlap.cpp
  src/synth/dataset.cpp
)
