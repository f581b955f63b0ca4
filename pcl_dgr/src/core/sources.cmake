# Sources of the core room, relative to pcl_dgr/.
set(PCL_DGR_CORE_SOURCES
)
