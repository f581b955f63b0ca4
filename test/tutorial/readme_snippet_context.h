#pragma once
// What the README's snippets take as given, as a user's program would have it.
#include <pcl/correspondence.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <iostream>
#include <vector>

static pcl::PointCloud<pcl::PointXYZ>::Ptr source(new pcl::PointCloud<pcl::PointXYZ>);
static pcl::PointCloud<pcl::PointXYZ>::Ptr target(new pcl::PointCloud<pcl::PointXYZ>);
static pcl::CorrespondencesPtr putative(new pcl::Correspondences);
static Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
static std::vector<pcl::PointCloud<pcl::PointXYZ>::Ptr> fragments;
static std::vector<pcl::PointCloud<pcl::PointXYZ>::Ptr> scans; // a LiDAR sequence, in order
static std::vector<Eigen::Matrix4d> odometry;                  // odometry[k]: p_k = odometry[k] p_{k+1}
static Eigen::Matrix3Xf src(3, 0), tgt(3, 0);                  // points outside a pcl::PointCloud
