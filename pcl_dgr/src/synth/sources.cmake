# Sources of the synth room, relative to pcl_dgr/.
set(PCL_DGR_SYNTH_SOURCES
)
