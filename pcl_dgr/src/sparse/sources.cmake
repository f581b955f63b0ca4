# Sources of the sparse room, relative to pcl_dgr/.
set(PCL_DGR_SPARSE_SOURCES
)
