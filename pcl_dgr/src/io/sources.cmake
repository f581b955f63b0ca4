# Sources of the io room, relative to pcl_dgr/.
set(PCL_DGR_IO_SOURCES
)
