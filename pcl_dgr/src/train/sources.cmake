# Sources of the train room, relative to pcl_dgr/.
set(PCL_DGR_TRAIN_SOURCES
)
