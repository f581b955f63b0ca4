#pragma once
/// @file Umbrella header of the synthetic data generator (namespace pcl_dgr::synth): indoor rooms,
/// scan sequences, object scans and street LiDAR scans.

#include <pcl_dgr/synth/dataset.h>
#include <pcl_dgr/synth/fusion.h>
#include <pcl_dgr/synth/lidar.h>
#include <pcl_dgr/synth/object_scan.h>
#include <pcl_dgr/synth/overlap.h>
#include <pcl_dgr/synth/random.h>
#include <pcl_dgr/synth/scene.h>
#include <pcl_dgr/synth/scene_generator.h>
#include <pcl_dgr/synth/sensor.h>
#include <pcl_dgr/synth/sequence.h>
#include <pcl_dgr/synth/street_scan.h>
#include <pcl_dgr/synth/trajectory.h>
