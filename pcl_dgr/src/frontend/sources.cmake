# Sources of the frontend room, relative to pcl_dgr/.
set(PCL_DGR_FRONTEND_SOURCES
)
