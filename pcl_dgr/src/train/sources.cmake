# Sources of the train room (datasets of correspondences, losses, the training loop), relative to pcl_dgr/.
set(PCL_DGR_TRAIN_SOURCES
  src/train/correspondence_dataset.cpp
  src/train/losses.cpp
  src/train/classifier_metrics.cpp
  src/train/confidence_calibration.cpp
  src/train/trainer.cpp
  src/train/feature_trainer.cpp
)
