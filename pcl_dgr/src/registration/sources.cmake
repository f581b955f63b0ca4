# Sources of the registration room, relative to pcl_dgr/.
set(PCL_DGR_REGISTRATION_SOURCES
)
