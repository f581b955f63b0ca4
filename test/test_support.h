#pragma once
// Shared helpers for the test executables: locating the real data and comparing poses.
#include <catch2/catch.hpp>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <filesystem>
#include <string>

namespace pcl_dgr_test {

/// The folder with the real scans (CMake cache variable PCL_DGR_DATA_DIR). Fails the running test
/// with a clear message when it is missing: tests that need real data never skip silently.
inline std::filesystem::path dataDir()
{
  const std::filesystem::path dir(PCL_DGR_DATA_DIR);
  if (!std::filesystem::is_directory(dir))
    FAIL("real test data not found at '"
         << dir.string() << "': configure with -DPCL_DGR_DATA_DIR=<folder holding 3dmatch/, stanford_bunny/, ...>");
  return dir;
}

/// A file inside the data folder; fails the test when it does not exist.
inline std::string dataFile(const std::string& relative)
{
  const auto path = dataDir() / relative;
  if (!std::filesystem::exists(path))
    FAIL("real test data file missing: '" << path.string() << "'");
  return path.string();
}

/// Rotation error in degrees between two rigid transforms (the benchmark's RE).
inline double rotationErrorDeg(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth)
{
  const Eigen::Matrix3d dR = estimate.topLeftCorner<3, 3>().transpose() * truth.topLeftCorner<3, 3>();
  const double c = std::max(-1.0, std::min(1.0, (dR.trace() - 1.0) / 2.0));
  return std::acos(c) * 180.0 / M_PI;
}

/// Translation error in metres (the benchmark's TE).
inline double translationError(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth)
{
  return (estimate.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm();
}

} // namespace pcl_dgr_test
