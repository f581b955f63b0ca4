# Sources of the io room (files; PCL), relative to pcl_dgr/.
set(PCL_DGR_IO_SOURCES
  src/io/point_cloud_io.cpp
  src/io/ply_format.cpp
  src/io/pcd_format.cpp
  src/io/pair_list.cpp
)
