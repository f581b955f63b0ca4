#pragma once
// Inputs of the benchmark: registration pairs, clouds voxelised and described once, seeded motions.
#include <pcl_dgr/frontend/cloud_scale.h>
#include <pcl_dgr/frontend/front_end.h>
#include <pcl_dgr/io/pair_list.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace pcl_dgr_bench {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Features = pcl::PointCloud<pcl::FPFHSignature33>;

/// A cloud as every method receives it: moved (when the problem moves it), then voxelised (first
/// point per voxel) and described by FPFH, exactly as a user's cloud arrives; each step timed.
struct PreparedCloud {
  std::string path;
  Cloud::Ptr voxels;
  Features::Ptr features;
  pcl_dgr::frontend::FeatureMatrix descriptors;
  std::vector<char> valid;
  std::size_t raw_points = 0;
  double load_seconds = 0.0;
  double voxelize_seconds = 0.0;
  double feature_seconds = 0.0;
};

/// Reads each file once and prepares clouds through the library's front end (thread-safe).
class CloudCache {
public:
  /// @param front_end the front end of the DGR parameters under test (voxel size, FPFH radii,
  /// normal orientation); every method gets the clouds it produces
  CloudCache(const pcl_dgr::frontend::FrontEndOptions& front_end, int feature_threads);
  /// The file under `motion`, applied to the raw points before voxelisation and features. Unmoved
  /// clouds are cached; moved ones are prepared anew on every call.
  std::shared_ptr<const PreparedCloud> get(const std::string& path,
                                           const Eigen::Matrix4d& motion = Eigen::Matrix4d::Identity());
  /// The scale of the file's points as read (frontend::measureCloudScale), cached.
  pcl_dgr::frontend::CloudScale scale(const std::string& path);

private:
  std::shared_ptr<const Cloud> raw(const std::string& path, double* load_seconds);
  pcl_dgr::frontend::FrontEndOptions front_end_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<const Cloud>> raw_;
  std::map<std::string, std::shared_ptr<const PreparedCloud>> clouds_;
  std::map<std::string, pcl_dgr::frontend::CloudScale> scales_;
};

/// One benchmark problem: a pair under one seeded motion of the source.
struct Problem {
  std::string pair_name;
  int rotation = -1; ///< -1: as given; k >= 0: the k-th seeded random motion
  std::string source_path, target_path;
  Eigen::Matrix4d motion = Eigen::Matrix4d::Identity();       ///< applied to the source as read from its file
  Eigen::Matrix4d ground_truth = Eigen::Matrix4d::Identity(); ///< of the moved pair: T M^-1
  double overlap = -1.0;                                      ///< when known (synthetic data), else -1
  double voxel_size = 0.0; ///< with --voxel auto: the pair's voxel read off its two files
};

/// A seeded rigid motion: rotation uniform over SO(3), translation uniform in a cube of side 2 x
/// max_translation. The same (seed, pair, k) always gives the same motion.
Eigen::Matrix4d randomMotion(std::uint64_t seed, std::uint64_t pair_index, int k, double max_translation);

/// The problems of a pair list: each pair as given, then `rotations` moved copies (the
/// benchmark's "K seeded random rotations of each source").
std::vector<Problem> makeProblems(const std::vector<pcl_dgr::io::RegistrationPair>& pairs, int rotations,
                                  std::uint64_t seed, double max_translation, bool include_unrotated);

/// Reads "src tgt overlap" lines (the synthetic generator's overlaps.txt) keyed by "src tgt"
/// resolved against the file's folder.
std::map<std::pair<std::string, std::string>, double> readOverlaps(const std::string& path);

} // namespace pcl_dgr_bench
