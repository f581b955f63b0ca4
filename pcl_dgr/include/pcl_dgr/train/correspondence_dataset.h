#pragma once
/// @file Training data of the 6D inlier network: the putative correspondences of registration
/// pairs with their ground truth, built by the inference front end.

#include <pcl_dgr/frontend/front_end.h>
#include <pcl_dgr/io/pair_list.h>

#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>
#include <pcl_dgr/export.h>

PCL_DGR_API_BEGIN

namespace pcl_dgr {
namespace synth {
struct Dataset;
}
namespace train {

/// @brief Putative correspondences of one pair: column i of `source` (source voxel point, source
/// frame) matched to column i of `target` (target frame); p_tgt = ground_truth * p_src.
struct CorrespondenceSet {
  std::string name;
  Eigen::Matrix3Xf source;
  Eigen::Matrix3Xf target;
  Eigen::Matrix4d ground_truth = Eigen::Matrix4d::Identity();
  double overlap = -1.0; ///< when known (synthetic pairs)

  std::size_t size() const { return static_cast<std::size_t>(source.cols()); }
  /// @brief Inlier labels: ||T* x - y|| < radius (the reference uses 4 voxels).
  std::vector<char> labels(double radius) const;
  /// @brief Fraction of correspondences that are inliers at `radius`.
  double inlierRatio(double radius) const;
};

/// @brief Progress: items done out of total.
using DatasetProgress = std::function<void(std::size_t done, std::size_t total)>;

/// @brief Correspondences of pairs read from disk (pairs.txt or a 3DMatch benchmark). Each cloud
/// goes through the front end once. `scale` multiplies every cloud (and the ground-truth
/// translation), e.g. to bring the 0.15 m Stanford bunny to room size; kAutomaticScale scales each
/// pair so that the voxel the inference reads off it (frontend::chooseVoxelSize, snapped to front_end.voxel_size as the inference snaps to the network's)
/// becomes front_end.voxel_size: the network then trains on clouds as it will see them at any scale.
constexpr double kAutomaticScale = 0.0;
std::vector<CorrespondenceSet> buildFromPairs(const std::vector<io::RegistrationPair>& pairs,
                                              const frontend::FrontEndOptions& front_end, double scale = 1.0,
                                              const DatasetProgress& progress = {});

/// @brief Correspondences of the pairs of a synthetic dataset (in memory).
std::vector<CorrespondenceSet> buildFromSynthetic(const synth::Dataset& dataset,
                                                  const frontend::FrontEndOptions& front_end,
                                                  const DatasetProgress& progress = {});

/// @brief Crops of one real scan into two overlapping, differently resampled pieces with a known
/// (identity-composed) relative motion: extra real-sensor training pairs from scans without
/// partners. Deterministic per seed.
std::vector<CorrespondenceSet> buildFromScanCrops(const std::string& scan_path, int num_pairs, double crop_size,
                                                  const frontend::FrontEndOptions& front_end, std::uint64_t seed);

/// @brief Binary cache of correspondence sets (versioned, checked on load), stamped with the
/// front end that built them (FrontEndOptions::signature()).
void saveCorrespondenceSets(const std::string& path, const std::vector<CorrespondenceSet>& sets,
                            const std::string& front_end_signature);
/// @throws io::IoError if the file is missing, truncated, of another version, or was built by
/// another front end than `front_end_signature` (the network must be trained on what inference gives it).
std::vector<CorrespondenceSet> loadCorrespondenceSets(const std::string& path, const std::string& front_end_signature);

} // namespace train
} // namespace pcl_dgr

PCL_DGR_API_END
