# Tests of the train room (paths relative to test/).
pcl_dgr_add_test_executable(test_train LABEL train SOURCES train/test_losses.cpp train/test_trainer.cpp train/test_feature_trainer.cpp LINK pcl_dgr_training)
